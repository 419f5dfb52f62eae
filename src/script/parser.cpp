#include "script/parser.h"

#include "script/keywords.h"

#include <algorithm>
#include <map>
#include <unordered_map>

namespace hf::script {

namespace {

struct Macro {
  std::string name;                 // upper-case
  std::vector<std::string> params;  // "$SIDE"... upper-case, with the '$'
  std::unordered_map<std::string, std::size_t> paramIndex;  // params[i] -> i: substitution costs a lookup, not a scan
  std::vector<RawCommand> body;
  FileLoc loc;
};

bool isIdentChar(char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '_'; }

// INCLUDE reads only files named *.hf (any case): diagnostics quote the lines of what it reads, so
// `INCLUDE /etc/passwd` must not print that file line by line as "unknown command" errors.
bool isScriptFileName(const std::filesystem::path& path) { return toUpper(path.extension().string()) == ".HF"; }

class Parser {
 public:
  Parser(SourceManager* sources, Diagnostics& diagnostics, const ResourceLimits& limits = {})
      : sources_(sources), diagnostics_(diagnostics), limits_(limits) {}

  std::vector<RawCommand> run(const SourceFile& file) {
    includeStack_.push_back(file.path.lexically_normal().string());
    parseFile(file);
    return std::move(out_);
  }

 private:
  void parseFile(const SourceFile& file) {
    Lexer lexer(file, diagnostics_);
    for (TokenLine line; lexer.next(line);) {
      RawCommand command = toCommand(std::move(line));
      std::string upper = toUpper(command.name.text);
      if (upper == "DEFINE") {
        parseDefine(command, lexer);
      } else if (upper == "END") {
        diagnostics_.error(command.name.loc, command.name.length, "END without a DEFINE");
      } else if (upper == "INCLUDE") {
        include(command, file);
      } else {
        emit(std::move(command), 0);
      }
      if (tooLarge_) return;
    }
  }

  static RawCommand toCommand(TokenLine line) {
    RawCommand command;
    command.name = std::move(line.tokens.front());
    command.args.assign(std::make_move_iterator(line.tokens.begin() + 1), std::make_move_iterator(line.tokens.end()));
    command.endLoc = line.endLoc;
    return command;
  }

  void include(const RawCommand& command, const SourceFile& from) {
    if (command.args.size() != 1) {
      const FileLoc& loc = command.args.empty() ? command.endLoc : command.args[1].loc;
      diagnostics_.error(loc, 1, command.args.empty() ? "INCLUDE: missing file name" : "INCLUDE: unexpected extra argument '" + command.args[1].text + "'");
      return;
    }
    const Token& name = command.args[0];
    if (!sources_) {
      diagnostics_.error(name.loc, name.length, "INCLUDE is not available here");
      return;
    }
    std::filesystem::path path(name.text);
    if (path.is_relative()) path = from.path.parent_path() / path;
    if (!isScriptFileName(path)) {
      diagnostics_.error(name.loc, name.length, "INCLUDE: cannot read '" + path.string() + "': INCLUDE reads only script files, named *.hf");
      return;
    }
    std::string key = path.lexically_normal().string();
    if (std::find(includeStack_.begin(), includeStack_.end(), key) != includeStack_.end()) {
      diagnostics_.error(name.loc, name.length, "INCLUDE cycle: '" + name.text + "' is already being read");
      return;
    }
    if (includeStack_.size() >= static_cast<std::size_t>(kMaxIncludeDepth)) {
      diagnostics_.error(name.loc, name.length, "INCLUDE nested more than " + std::to_string(kMaxIncludeDepth) + " deep");
      return;
    }
    // Counted before the file is read: 2^24 INCLUDEs of an empty file, each nested only 24 deep, must
    // stop here, not after a minute and gigabytes.
    if (includesRead_ >= limits_.includes) {
      diagnostics_.error(name.loc, name.length,
                         "INCLUDE: more than " + std::to_string(limits_.includes) + " INCLUDE commands in the script and the files it includes (" +
                             raiseLimitHint("includes", limits_.includes) + ")");
      tooLarge_ = true;
      return;
    }
    ++includesRead_;
    std::string error;
    const SourceFile* file = sources_->load(path, &error);
    if (!file) {
      diagnostics_.error(name.loc, name.length, "INCLUDE: cannot read '" + path.string() + "': " + error);
      return;
    }
    includeStack_.push_back(key);
    parseFile(*file);
    includeStack_.pop_back();
  }

  // DEFINE NAME $a $b ... / body lines / END, the lines after the DEFINE read from `lexer` up to
  // and with the END (or to the end of the file when there is none).
  void parseDefine(const RawCommand& define, Lexer& lexer) {
    Macro macro;
    macro.loc = define.name.loc;
    bool ok = true;
    bool checkBody = true;  // not against a parameter list that was refused
    if (define.args.empty()) {
      diagnostics_.error(define.endLoc, 1, "DEFINE: missing the new command's name");
      ok = false;
    } else {
      const Token& name = define.args[0];
      macro.name = toUpper(name.text);
      if (isBuiltinCommand(macro.name)) {
        diagnostics_.error(name.loc, name.length, "DEFINE: '" + name.text + "' is a built-in command and cannot be redefined");
        ok = false;
      } else if (auto it = macros_.find(macro.name); it != macros_.end()) {
        diagnostics_.error(name.loc, name.length, "DEFINE: '" + name.text + "' is already defined (line " + std::to_string(it->second.loc.line) + ")");
        ok = false;
      } else if (name.text.empty() || name.text[0] == '$' || !std::all_of(name.text.begin(), name.text.end(), isIdentChar)) {
        diagnostics_.error(name.loc, name.length, "DEFINE: a command name is letters, digits and '_', got '" + name.text + "'");
        ok = false;
      }
      const std::size_t declared = define.args.size() - 1;
      if (declared > limits_.macroParameters) {
        // At the first parameter beyond the limit; none is read.
        const Token& first = define.args[static_cast<std::size_t>(limits_.macroParameters) + 1];
        diagnostics_.error(first.loc, first.length,
                           "DEFINE: " + name.text + " has " + std::to_string(declared) + " parameters, more than " +
                               std::to_string(limits_.macroParameters) + " (" + raiseLimitHint("macro-parameters", limits_.macroParameters) + ")");
        ok = false;
        checkBody = false;
      }
      for (std::size_t p = 1; checkBody && p < define.args.size(); ++p) {
        const Token& param = define.args[p];
        std::string upper = toUpper(param.text);
        bool wellFormed = upper.size() > 1 && upper[0] == '$' && std::all_of(upper.begin() + 1, upper.end(), isIdentChar);
        if (!wellFormed) {
          diagnostics_.error(param.loc, param.length, "DEFINE: a parameter is '$' and a name, got '" + param.text + "'");
          ok = false;
        } else if (!macro.paramIndex.emplace(upper, macro.params.size()).second) {
          diagnostics_.error(param.loc, param.length, "DEFINE: parameter '" + param.text + "' appears twice");
          ok = false;
        }
        macro.params.push_back(std::move(upper));
      }
    }
    int nested = 0;  // DEFINEs wrongly written inside this one, so their END does not close it
    bool ended = false;
    for (TokenLine line; lexer.next(line);) {
      std::string upper = toUpper(line.tokens.front().text);
      if (upper == "END" && nested > 0) {
        --nested;
        continue;
      }
      if (upper == "END") {
        if (line.tokens.size() > 1) {
          const Token& extra = line.tokens[1];
          diagnostics_.error(extra.loc, extra.length, "END: unexpected extra argument '" + extra.text + "'");
        }
        ended = true;
        break;
      }
      RawCommand command = toCommand(std::move(line));
      if (upper == "DEFINE" || upper == "INCLUDE") {
        diagnostics_.error(command.name.loc, command.name.length, upper + " is not allowed inside DEFINE (line " + std::to_string(macro.loc.line) + ")");
        ok = false;
        if (upper == "DEFINE") ++nested;
        continue;
      }
      if (checkBody) ok = checkParameters(command, macro) && ok;
      // Bodies are held until the end, so they count towards the commands a script may hold.
      if (bodyCommands_ >= kMaxCommands) {
        diagnostics_.error(command.name.loc, command.name.length, "DEFINE bodies hold more than " + std::to_string(kMaxCommands) + " commands");
        tooLarge_ = true;
        return;
      }
      ++bodyCommands_;
      macro.body.push_back(std::move(command));
    }
    if (!ended) {
      diagnostics_.error(define.name.loc, define.name.length, "DEFINE without END");
      return;
    }
    if (ok) macros_.emplace(macro.name, std::move(macro));
  }

  // Every $word in a body must be one of the macro's parameters.
  bool checkParameters(const RawCommand& command, const Macro& macro) {
    bool ok = true;
    auto check = [&](const Token& token) {
      for (std::size_t p = token.text.find('$'); p != std::string::npos; p = token.text.find('$', p + 1)) {
        std::size_t end = p + 1;
        while (end < token.text.size() && isIdentChar(token.text[end])) ++end;
        std::string param = toUpper(token.text.substr(p, end - p));
        if (!macro.paramIndex.contains(param)) {
          // Appending rather than "literal" + string: GCC 12 warns falsely on the latter (bug 105329).
          std::string message = "'";
          message += token.text.substr(p, end - p);
          message += "' is not a parameter of ";
          message += macro.name;
          diagnostics_.error(token.loc, token.length, std::move(message));
          ok = false;
        }
      }
    };
    check(command.name);
    for (const Token& arg : command.args) check(arg);
    return ok;
  }

  // Appends a command, expanding it first if it calls a user-defined command.
  void emit(RawCommand command, int depth) {
    if (tooLarge_) return;
    auto it = macros_.find(toUpper(command.name.text));
    if (it == macros_.end()) {
      if (out_.size() >= kMaxCommands) {
        diagnostics_.error(command.name.loc, command.name.length, "the script expands to more than " + std::to_string(kMaxCommands) + " commands");
        tooLarge_ = true;
        return;
      }
      out_.push_back(std::move(command));
      return;
    }
    const Macro& macro = it->second;
    if (std::find(active_.begin(), active_.end(), &macro) != active_.end()) {
      std::string chain;
      for (const Macro* active : active_) chain += active->name + " -> ";
      diagnostics_.error(command.name.loc, command.name.length, "recursive command " + macro.name + " (" + chain + macro.name + ")");
      noteExpansion(command, diagnostics_);
      return;
    }
    if (depth >= kMaxExpansionDepth) {
      diagnostics_.error(command.name.loc, command.name.length, "user-defined commands nested more than " + std::to_string(kMaxExpansionDepth) + " deep");
      return;
    }
    if (command.args.size() != macro.params.size()) {
      std::string params;
      for (const std::string& p : macro.params) params += (params.empty() ? "" : " ") + p;
      const FileLoc& loc = command.args.size() > macro.params.size() ? command.args[macro.params.size()].loc : command.endLoc;
      diagnostics_.error(loc, 1, macro.name + " takes " + std::to_string(macro.params.size()) + " argument" + (macro.params.size() == 1 ? "" : "s") +
                                     (params.empty() ? "" : " (" + params + ")") + ", got " + std::to_string(command.args.size()));
      noteExpansion(command, diagnostics_);
      return;
    }
    active_.push_back(&macro);
    auto frame = std::make_shared<const ExpansionFrame>(ExpansionFrame{macro.name, command.name.loc, command.expansion});
    for (const RawCommand& line : macro.body) {
      RawCommand expanded = line;
      substitute(expanded.name, macro, command);
      for (Token& arg : expanded.args) substitute(arg, macro, command);
      expanded.expansion = frame;
      emit(std::move(expanded), depth + 1);
      if (tooLarge_) break;
    }
    active_.pop_back();
  }

  static void substitute(Token& token, const Macro& macro, const RawCommand& call) {
    if (token.text.find('$') == std::string::npos) return;
    if (auto whole = macro.paramIndex.find(toUpper(token.text)); whole != macro.paramIndex.end()) {
      // The whole word is the parameter: take the argument, with its own location.
      token = call.args[whole->second];
      return;
    }
    std::string result;
    for (std::size_t i = 0; i < token.text.size();) {
      if (token.text[i] != '$') {
        result += token.text[i++];
        continue;
      }
      std::size_t end = i + 1;
      while (end < token.text.size() && isIdentChar(token.text[end])) ++end;
      auto found = macro.paramIndex.find(toUpper(std::string_view(token.text).substr(i, end - i)));
      if (found == macro.paramIndex.end()) result.append(token.text, i, end - i);
      else result += call.args[found->second].text;
      i = end;
    }
    token.text = std::move(result);
  }

  SourceManager* sources_;
  Diagnostics& diagnostics_;
  ResourceLimits limits_;
  std::map<std::string, Macro> macros_;
  std::vector<const Macro*> active_;       // user-defined commands being expanded (macros_ never moves them)
  std::vector<std::string> includeStack_;  // normalised paths of the files being read
  std::uint64_t includesRead_ = 0;         // INCLUDE commands that read a file, towards limits_.includes
  std::vector<RawCommand> out_;
  std::size_t bodyCommands_ = 0;           // lines of all DEFINE bodies, towards kMaxCommands
  bool tooLarge_ = false;
};

}  // namespace

void noteExpansion(const RawCommand& command, Diagnostics& diagnostics) {
  noteExpansion(command.expansion.get(), diagnostics);
}

void noteExpansion(const ExpansionFrame* frame, Diagnostics& diagnostics) {
  for (; frame; frame = frame->caller.get()) {
    // Once the list is full a note is only counted: do not build its text (a million errors in
    // deep expansions would build tens of millions of strings for nothing).
    const bool kept = diagnostics.all().size() < Diagnostics::kMaxKept;
    diagnostics.note(frame->callLoc, static_cast<int>(frame->macro.size()), kept ? "in " + frame->macro + " called here" : std::string());
  }
}

std::vector<RawCommand> parseCommands(const SourceFile& file, SourceManager& sources, Diagnostics& diagnostics,
                                      const ResourceLimits& limits) {
  return Parser(&sources, diagnostics, limits).run(file);
}

std::vector<RawCommand> parseCommands(const SourceFile& file, Diagnostics& diagnostics) {
  return Parser(nullptr, diagnostics).run(file);
}

}  // namespace hf::script
