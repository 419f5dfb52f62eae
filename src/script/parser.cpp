#include "script/parser.h"

#include "script/keywords.h"

#include <algorithm>
#include <map>

namespace hf::script {

namespace {

struct Macro {
  std::string name;                 // upper-case
  std::vector<std::string> params;  // "$SIDE"... upper-case, with the '$'
  std::vector<RawCommand> body;
  FileLoc loc;
};

bool isIdentChar(char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '_'; }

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
    std::vector<TokenLine> lines = tokenize(file, diagnostics_);
    for (std::size_t i = 0; i < lines.size(); ++i) {
      RawCommand command = toCommand(std::move(lines[i]));
      std::string upper = toUpper(command.name.text);
      if (upper == "DEFINE") {
        i = parseDefine(command, lines, i);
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
    std::string key = path.lexically_normal().string();
    if (std::find(includeStack_.begin(), includeStack_.end(), key) != includeStack_.end()) {
      diagnostics_.error(name.loc, name.length, "INCLUDE cycle: '" + name.text + "' is already being read");
      return;
    }
    if (includeStack_.size() >= static_cast<std::size_t>(kMaxIncludeDepth)) {
      diagnostics_.error(name.loc, name.length, "INCLUDE nested more than " + std::to_string(kMaxIncludeDepth) + " deep");
      return;
    }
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

  // DEFINE NAME $a $b ... / body lines / END. Returns the index of the END line.
  std::size_t parseDefine(const RawCommand& define, std::vector<TokenLine>& lines, std::size_t at) {
    Macro macro;
    macro.loc = define.name.loc;
    bool ok = true;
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
      for (std::size_t p = 1; p < define.args.size(); ++p) {
        const Token& param = define.args[p];
        std::string upper = toUpper(param.text);
        bool wellFormed = upper.size() > 1 && upper[0] == '$' && std::all_of(upper.begin() + 1, upper.end(), isIdentChar);
        if (!wellFormed) {
          diagnostics_.error(param.loc, param.length, "DEFINE: a parameter is '$' and a name, got '" + param.text + "'");
          ok = false;
        } else if (std::find(macro.params.begin(), macro.params.end(), upper) != macro.params.end()) {
          diagnostics_.error(param.loc, param.length, "DEFINE: parameter '" + param.text + "' appears twice");
          ok = false;
        }
        macro.params.push_back(upper);
      }
    }
    std::size_t i = at + 1;
    int nested = 0;  // DEFINEs wrongly written inside this one, so their END does not close it
    for (; i < lines.size(); ++i) {
      std::string upper = toUpper(lines[i].tokens.front().text);
      if (upper == "END" && nested > 0) {
        --nested;
        continue;
      }
      if (upper == "END") {
        if (lines[i].tokens.size() > 1) {
          const Token& extra = lines[i].tokens[1];
          diagnostics_.error(extra.loc, extra.length, "END: unexpected extra argument '" + extra.text + "'");
        }
        break;
      }
      RawCommand command = toCommand(std::move(lines[i]));
      if (upper == "DEFINE" || upper == "INCLUDE") {
        diagnostics_.error(command.name.loc, command.name.length, upper + " is not allowed inside DEFINE (line " + std::to_string(macro.loc.line) + ")");
        ok = false;
        if (upper == "DEFINE") ++nested;
        continue;
      }
      ok = checkParameters(command, macro) && ok;
      macro.body.push_back(std::move(command));
    }
    if (i == lines.size()) {
      diagnostics_.error(define.name.loc, define.name.length, "DEFINE without END");
      return lines.size();
    }
    if (ok) macros_.emplace(macro.name, std::move(macro));
    return i;
  }

  // Every $word in a body must be one of the macro's parameters.
  bool checkParameters(const RawCommand& command, const Macro& macro) {
    bool ok = true;
    auto check = [&](const Token& token) {
      for (std::size_t p = token.text.find('$'); p != std::string::npos; p = token.text.find('$', p + 1)) {
        std::size_t end = p + 1;
        while (end < token.text.size() && isIdentChar(token.text[end])) ++end;
        std::string param = toUpper(token.text.substr(p, end - p));
        if (std::find(macro.params.begin(), macro.params.end(), param) == macro.params.end()) {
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
    if (std::find(active_.begin(), active_.end(), macro.name) != active_.end()) {
      std::string chain;
      for (const std::string& name : active_) chain += name + " -> ";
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
    active_.push_back(macro.name);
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
    std::string upper = toUpper(token.text);
    for (std::size_t p = 0; p < macro.params.size(); ++p) {
      if (upper == macro.params[p]) {
        // The whole word is the parameter: take the argument, with its own location.
        token = call.args[p];
        return;
      }
    }
    std::string result;
    for (std::size_t i = 0; i < token.text.size();) {
      if (token.text[i] != '$') {
        result += token.text[i++];
        continue;
      }
      std::size_t end = i + 1;
      while (end < token.text.size() && isIdentChar(token.text[end])) ++end;
      std::string param = toUpper(token.text.substr(i, end - i));
      auto found = std::find(macro.params.begin(), macro.params.end(), param);
      result += found == macro.params.end() ? token.text.substr(i, end - i) : call.args[found - macro.params.begin()].text;
      i = end;
    }
    token.text = std::move(result);
  }

  SourceManager* sources_;
  Diagnostics& diagnostics_;
  ResourceLimits limits_;
  std::map<std::string, Macro> macros_;
  std::vector<std::string> active_;        // user-defined commands being expanded
  std::vector<std::string> includeStack_;  // normalised paths of the files being read
  std::vector<RawCommand> out_;
  bool tooLarge_ = false;
};

}  // namespace

void noteExpansion(const RawCommand& command, Diagnostics& diagnostics) {
  noteExpansion(command.expansion.get(), diagnostics);
}

void noteExpansion(const ExpansionFrame* frame, Diagnostics& diagnostics) {
  for (; frame; frame = frame->caller.get())
    diagnostics.note(frame->callLoc, static_cast<int>(frame->macro.size()), "in " + frame->macro + " called here");
}

std::vector<RawCommand> parseCommands(const SourceFile& file, SourceManager& sources, Diagnostics& diagnostics,
                                      const ResourceLimits& limits) {
  return Parser(&sources, diagnostics, limits).run(file);
}

std::vector<RawCommand> parseCommands(const SourceFile& file, Diagnostics& diagnostics) {
  return Parser(nullptr, diagnostics).run(file);
}

}  // namespace hf::script
