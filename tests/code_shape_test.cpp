// The acceptance rules of issue 20, checked on the source tree (HF_SOURCE_DIR/src) so they stay true:
//   a. no file under src/ over 700 lines;
//   b. no function under src/ over 120 lines unless the line right above its signature, or the
//      comment block right above it, gives the reason as `// Long: <why it is one piece>`;
//   c. each stage folder src/<stage>/ links exactly the stages its sources include: the first path
//      components of its `#include "<stage>/..."` lines (its own left out) are the hf_<stage>
//      libraries its CMakeLists.txt names in target_link_libraries (PUBLIC, PRIVATE and INTERFACE
//      alike; its own library left out).
// Functions are found by a heuristic (findFunctions below), tested on small strings first
// (CodeShapeHeuristic). docs/testing.md describes the rules and the reason marker. Label: shape.
#include <gtest/gtest.h>

#include <algorithm>
#include <cctype>
#include <cstddef>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <string_view>
#include <vector>

namespace {

namespace fs = std::filesystem;

constexpr std::size_t kMaxFileLines = 700;
constexpr int kMaxFunctionLines = 120;
constexpr std::string_view kReasonMarker = "// Long: ";

bool isIdentifierChar(char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '_'; }

std::string trimmed(std::string_view text) {
  const std::size_t first = text.find_first_not_of(" \t\r\n");
  if (first == std::string_view::npos) return {};
  return std::string(text.substr(first, text.find_last_not_of(" \t\r\n") - first + 1));
}

// Is the quote at `at` the start of a raw string literal (R"delim( ... )delim", with an optional
// u8 / u / U / L prefix)?
bool startsRawString(std::string_view code, std::size_t at) {
  std::size_t begin = at;
  while (begin > 0 && isIdentifierChar(code[begin - 1])) --begin;
  const std::string_view prefix = code.substr(begin, at - begin);
  return prefix == "R" || prefix == "u8R" || prefix == "uR" || prefix == "UR" || prefix == "LR";
}

// Is the apostrophe at `at` a digit separator (1'000'000) rather than the start of a char literal?
bool isDigitSeparator(std::string_view code, std::size_t at) {
  std::size_t begin = at;
  while (begin > 0 && (isIdentifierChar(code[begin - 1]) || code[begin - 1] == '\'' || code[begin - 1] == '.')) --begin;
  return begin < at && std::isdigit(static_cast<unsigned char>(code[begin]));
}

// `source` with comments, preprocessor lines and the contents of string and char literals turned
// into spaces (quotes and newlines kept), so that the braces left are the code's own.
std::string blankOut(std::string_view source) {
  std::string out(source);
  const std::size_t n = source.size();
  auto blank = [&](std::size_t from, std::size_t to) {
    for (std::size_t k = from; k < std::min(to, n); ++k)
      if (out[k] != '\n') out[k] = ' ';
  };
  bool lineStart = true;  // nothing but whitespace yet on this line
  std::size_t i = 0;
  while (i < n) {
    const char c = source[i];
    const char next = i + 1 < n ? source[i + 1] : '\0';
    if (c == '\n') {
      lineStart = true;
      ++i;
    } else if (lineStart && c == '#') {  // a directive, with its backslash continuations
      std::size_t end = i;
      while (end < n && source[end] != '\n') end += source[end] == '\\' && end + 1 < n ? 2 : 1;
      blank(i, end);
      i = end;
    } else if (c == '/' && next == '/') {
      const std::size_t end = std::min(source.find('\n', i), n);
      blank(i, end);
      i = end;
    } else if (c == '/' && next == '*') {
      const std::size_t close = source.find("*/", i + 2);
      const std::size_t end = close == std::string_view::npos ? n : close + 2;
      blank(i, end);
      i = end;
      lineStart = false;
    } else if (c == '"' && startsRawString(source, i)) {
      const std::size_t open = source.find('(', i);
      const std::string closing = ")" + std::string(source.substr(i + 1, open - i - 1)) + "\"";
      const std::size_t close = open == std::string_view::npos ? std::string_view::npos : source.find(closing, open);
      const std::size_t end = close == std::string_view::npos ? n : close + closing.size();
      blank(i + 1, end - 1);
      i = end;
      lineStart = false;
    } else if (c == '"' || (c == '\'' && !isDigitSeparator(source, i))) {
      std::size_t end = i + 1;
      while (end < n && source[end] != c && source[end] != '\n') end += source[end] == '\\' ? 2 : 1;
      blank(i + 1, end);
      i = end + 1;
      lineStart = false;
    } else {
      if (!std::isspace(static_cast<unsigned char>(c))) lineStart = false;
      ++i;
    }
  }
  return out;
}

// The position of the brace closing the one at `open` in blanked code (npos when unbalanced).
std::size_t closingBrace(std::string_view code, std::size_t open) {
  int depth = 0;
  for (std::size_t i = open; i < code.size(); ++i) {
    if (code[i] == '{') ++depth;
    if (code[i] == '}' && --depth == 0) return i;
  }
  return std::string_view::npos;
}

// What a `{` opens, from the text before it since the last `;`, `{` or `}` of its scope (its head).
enum class Block { Namespace, Class, Function, MemberInit, Other };

struct Classified {
  Block block = Block::Other;
  std::string name;  // a function's (qualified) name
};

// The head without its leading `template <...>` lists and [[attributes]].
std::string withoutTemplatePrefix(std::string head) {
  for (;;) {
    head = trimmed(head);
    if (head.rfind("[[", 0) == 0 && head.find("]]") != std::string::npos) {
      head = head.substr(head.find("]]") + 2);
    } else if (head.rfind("template", 0) == 0 && trimmed(std::string_view(head).substr(8)).rfind('<', 0) == 0) {
      int depth = 0;
      std::size_t i = head.find('<');
      for (; i < head.size(); ++i) {
        if (head[i] == '<') ++depth;
        if (head[i] == '>' && --depth == 0) break;
      }
      head = i < head.size() ? head.substr(i + 1) : std::string();
    } else {
      return head;
    }
  }
}

Classified classify(const std::string& rawHead) {
  static const std::regex kNamespace(R"(\bnamespace\b)"), kExternC(R"(extern\s*"[^"]*")");
  static const std::regex kAfterOperator(R"(\boperator\s*$)"), kOperatorAngle(R"(\boperator\s*<*$)");
  static const std::regex kNotParameters(R"(\b(decltype|alignas|noexcept|__attribute__)\s*$)");
  const std::string head = withoutTemplatePrefix(rawHead);
  if (std::regex_search(head, kNamespace) || std::regex_match(head, kExternC)) return {Block::Namespace, {}};
  // The parameter list: the first `(` outside parentheses and template arguments that does not
  // belong to decltype(...), alignas(...), noexcept(...) or the name operator().
  std::size_t params = std::string::npos;
  int parens = 0, angles = 0;
  for (std::size_t i = 0; i < head.size(); ++i) {
    const char c = head[i];
    if (c == '(') {
      if (parens == 0 && angles == 0) {
        const std::string before = trimmed(std::string_view(head).substr(0, i));
        if (!std::regex_search(before, kAfterOperator) && !std::regex_search(before, kNotParameters)) {
          params = i;
          break;
        }
      }
      ++parens;
    } else if (c == ')') {
      --parens;
    } else if (parens == 0 && c == '<' && !std::regex_search(trimmed(std::string_view(head).substr(0, i)), kOperatorAngle)) {
      ++angles;
    } else if (parens == 0 && c == '>' && angles > 0 && head[i - 1] != '-') {
      --angles;
    }
  }
  static const std::regex kClassKeyword(R"(^(typedef\s+)?(class|struct|union|enum)\b)");
  const bool classKeyword = std::regex_search(head, kClassKeyword);
  if (params == std::string::npos) return {classKeyword ? Block::Class : Block::Other, {}};
  const std::string before = trimmed(std::string_view(head).substr(0, params));
  const bool isOperator = before.find("operator") != std::string::npos;
  if (before.empty() || (!isOperator && before.find('=') != std::string::npos) ||
      !(isIdentifierChar(before.back()) || before.back() == '>' || isOperator))
    return {Block::Other, {}};
  int depth = 0;
  std::size_t close = params;
  for (; close < head.size(); ++close) {
    if (head[close] == '(') ++depth;
    if (head[close] == ')' && --depth == 0) break;
  }
  const std::string tail = trimmed(std::string_view(head).substr(std::min(close + 1, head.size())));
  // The name: what follows the last space, * or & outside template arguments (and before the word
  // operator, whose symbol may hold any of them).
  const std::size_t op = before.find("operator");
  std::size_t nameStart = 0;
  angles = 0;
  for (std::size_t i = 0; i < std::min(op, before.size()); ++i) {
    if (before[i] == '<') ++angles;
    if (before[i] == '>' && angles > 0) --angles;
    if (angles == 0 && (std::isspace(static_cast<unsigned char>(before[i])) || before[i] == '*' || before[i] == '&')) nameStart = i + 1;
  }
  const std::string name = before.substr(nameStart);
  if (tail.size() >= 1 && tail[0] == ':' && tail.compare(0, 2, "::") != 0) {  // a constructor's initializer list
    const char last = trimmed(head).back();
    return {last == ')' || last == '}' ? Block::Function : Block::MemberInit, name};
  }
  static const std::regex kQualifiers(
      R"(^((const|volatile|noexcept|override|final|mutable|&&|&|noexcept\s*\([^)]*\))\s*)*(->.*|requires.*)?$)");
  if (std::regex_match(tail, kQualifiers)) return {Block::Function, name};
  return {Block::Other, {}};
}

// A function definition found in a source: its name and lines (1-based, from the first line of its
// signature, template line included, to its closing brace).
struct FunctionSpan {
  std::string name;
  int firstLine = 0, lastLine = 0;
  int lines() const { return lastLine - firstLine + 1; }
  bool operator==(const FunctionSpan&) const = default;
};

// The heuristic: in the code with comments, literals and preprocessor lines blanked out, each `{`
// at namespace or class scope (outside parentheses) is classified by the text before it (its
// head): `namespace` (and extern "C") and class/struct/union/enum heads open scopes that are looked
// into; a head that ends in a parameter list, then only qualifiers (const, noexcept, override, ...,
// a trailing return type) or a constructor's initializer list, starts a function definition, which
// runs to the matching `}`; anything else (a brace initializer, a lambda in an expression, an
// array) is skipped whole, as are the bodies of the functions found (so lambdas and local classes
// inside them are part of them).
std::vector<FunctionSpan> findFunctions(std::string_view source) {
  const std::string code = blankOut(source);
  std::vector<std::size_t> lineStarts{0};
  for (std::size_t i = 0; i < code.size(); ++i)
    if (code[i] == '\n') lineStarts.push_back(i + 1);
  auto lineOf = [&](std::size_t at) {
    return static_cast<int>(std::upper_bound(lineStarts.begin(), lineStarts.end(), at) - lineStarts.begin());
  };
  std::vector<FunctionSpan> found;
  std::vector<Block> scopes{Block::Namespace};
  std::string head;
  std::size_t headStart = 0;
  int parens = 0;
  auto resetHead = [&] { head.clear(); };
  for (std::size_t i = 0; i < code.size(); ++i) {
    const char c = code[i];
    if (head.empty() && std::isspace(static_cast<unsigned char>(c))) continue;
    if (head.empty()) headStart = i;
    if (parens > 0 || c == '(') {  // a parameter list or an argument list: all part of the head
      parens += c == '(' ? 1 : c == ')' ? -1 : 0;
      head += c;
    } else if (c == ';') {
      resetHead();
    } else if (c == '}') {
      if (scopes.size() > 1) scopes.pop_back();
      resetHead();
    } else if (c == '{') {
      const Classified what = classify(head);
      if (what.block == Block::Namespace || what.block == Block::Class) {
        scopes.push_back(what.block);
        resetHead();
        continue;
      }
      const std::size_t close = closingBrace(code, i);
      if (close == std::string::npos) break;
      if (what.block == Block::Function) {
        found.push_back({what.name, lineOf(headStart), lineOf(close)});
        resetHead();
      } else {
        head += "{}";  // the statement (or the initializer list) goes on after it
      }
      i = close;
    } else {
      head += c;
      static const std::regex kAccess(R"((public|protected|private)\s*:)");
      if (c == ':' && scopes.back() == Block::Class && std::regex_match(head, kAccess) && !(i + 1 < code.size() && code[i + 1] == ':'))
        resetHead();
    }
  }
  return found;
}

std::vector<std::string> splitLines(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

// Does the line right above `firstLine` (1-based), or the comment block it ends, give the reason?
bool hasLongReason(const std::vector<std::string>& lines, int firstLine) {
  for (int k = firstLine - 2; k >= 0; --k) {
    const std::string line = trimmed(lines[static_cast<std::size_t>(k)]);
    if (line.rfind("//", 0) != 0) return false;
    if (line.rfind(kReasonMarker, 0) == 0 && !trimmed(line.substr(kReasonMarker.size())).empty()) return true;
  }
  return false;
}

// The first path components of the source's `#include "<stage>/..."` lines.
std::set<std::string> includedFolders(const std::string& source) {
  static const std::regex kInclude(R"(^\s*#\s*include\s*"([A-Za-z0-9_]+)/)");
  std::set<std::string> folders;
  for (const std::string& line : splitLines(source)) {
    std::smatch match;
    if (std::regex_search(line, match, kInclude)) folders.insert(match[1]);
  }
  return folders;
}

// The hf_* libraries a CMakeLists.txt links: every hf_<name> among the arguments, after the
// target, of its target_link_libraries calls (comments left out).
std::set<std::string> linkedLibraries(const std::string& cmake) {
  std::string code;
  for (const std::string& line : splitLines(cmake)) {
    bool quoted = false;
    std::size_t end = 0;
    for (; end < line.size() && (quoted || line[end] != '#'); ++end)
      if (line[end] == '"') quoted = !quoted;
    code += line.substr(0, end) + "\n";
  }
  static const std::regex kCall(R"(target_link_libraries\s*\(\s*[^\s)]+([^)]*)\))", std::regex::icase);
  static const std::regex kLibrary(R"(\bhf_[A-Za-z0-9_]+)");
  std::set<std::string> libraries;
  for (std::sregex_iterator call(code.begin(), code.end(), kCall), end; call != end; ++call) {
    const std::string arguments = (*call)[1];
    for (std::sregex_iterator lib(arguments.begin(), arguments.end(), kLibrary); lib != end; ++lib) libraries.insert(lib->str());
  }
  return libraries;
}

std::string readFile(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

std::size_t lineCount(const std::string& text) {
  return static_cast<std::size_t>(std::count(text.begin(), text.end(), '\n')) + (!text.empty() && text.back() != '\n' ? 1 : 0);
}

const fs::path kSourceDir = fs::path(HF_SOURCE_DIR);

// Every regular file under src/, sorted.
std::vector<fs::path> sourceFiles() {
  std::vector<fs::path> files;
  for (const fs::directory_entry& entry : fs::recursive_directory_iterator(kSourceDir / "src"))
    if (entry.is_regular_file()) files.push_back(entry.path());
  std::sort(files.begin(), files.end());
  return files;
}

bool isCxx(const fs::path& path) {
  const std::string ext = path.extension().string();
  return ext == ".h" || ext == ".hpp" || ext == ".cpp" || ext == ".cc";
}

std::string inTree(const fs::path& path) { return fs::relative(path, kSourceDir).generic_string(); }

std::string joined(const std::set<std::string>& names) {
  std::string out;
  for (const std::string& name : names) out += (out.empty() ? "" : " ") + name;
  return out.empty() ? "none" : out;
}

// ---- the heuristic on small strings -----------------------------------------------------------

std::vector<FunctionSpan> spans(const std::string& source) { return findFunctions(source); }

TEST(CodeShapeHeuristic, FindsFunctionsAtNamespaceScopeWithTheirLines) {
  const std::string source =
      "#include \"core/math.h\"\n"          // 1
      "namespace hf::x {\n"                 // 2
      "int one() { return 1; }\n"           // 3
      "\n"                                  // 4
      "std::vector<int> Foo::two(int a,\n"  // 5
      "                          int b) const {\n"
      "  if (a) { return {a, b}; }\n"
      "  return {};\n"
      "}\n"  // 9
      "namespace {\n"
      "template <class T>\n"  // 11
      "T three(T t) noexcept {\n"
      "  return t;\n"
      "}\n"  // 14
      "}  // namespace\n"
      "}  // namespace hf::x\n";
  EXPECT_EQ(spans(source), (std::vector<FunctionSpan>{{"one", 3, 3}, {"Foo::two", 5, 9}, {"three", 11, 14}}));
}

TEST(CodeShapeHeuristic, LooksIntoClassesButNotIntoInitializersEnumsOrLambdas) {
  const std::string source =
      "struct Options : Base<decltype(f())> {\n"  // 1
      " public:\n"
      "  int count_{0};\n"
      "  std::vector<int> list_ = {1, 2};\n"
      "  enum class Kind { A, B };\n"
      "  explicit Options(int n) : count_(n), list_{n, n} {}\n"  // 6
      "  bool operator==(const Options& o) const {\n"          // 7
      "    return count_ == o.count_;\n"
      "  }\n"  // 9
      "  int operator()(int x) const { return x; }\n"  // 10
      " private:\n"
      "  void helper();\n"
      "};\n"
      "const auto kTable = std::array{1, 2, 3};\n"
      "const auto kLambda = [](int x) {\n"
      "  return x + 1;\n"
      "};\n"
      "int values[] = {1, 2, 3};\n"
      "void withDefault(Options o = {}, int n = int{2}) {\n"  // 19
      "  auto local = [&] { struct Inner { void f() {} }; };\n"
      "}\n";  // 21
  EXPECT_EQ(spans(source), (std::vector<FunctionSpan>{{"Options", 6, 6}, {"operator==", 7, 9}, {"operator()", 10, 10},
                                                      {"withDefault", 19, 21}}));
}

TEST(CodeShapeHeuristic, BracesInCommentsStringsAndCharsDoNotCount) {
  const std::string source =
      "// a comment with { and a function f() {\n"
      "/* a block comment {\n"
      "   void g() { */\n"
      "#define OPEN {\n"
      "const char* kText = \"} { \\\" }\";\n"
      "const char* kRaw = R\"x(\n"
      "  } void h() { \" )\n"
      ")x\";\n"
      "char open() { return '{'; }\n"  // 9
      "long big() { return 1'000'000; }\n"  // 10
      "extern \"C\" {\n"
      "void c() {}\n"  // 12
      "}\n";
  EXPECT_EQ(spans(source), (std::vector<FunctionSpan>{{"open", 9, 9}, {"big", 10, 10}, {"c", 12, 12}}));
}

TEST(CodeShapeHeuristic, TheReasonIsTheLineAboveOrInTheCommentBlockAbove) {
  const std::vector<std::string> lines = {
      "// Long: the command table, one case per command.",  // 1
      "void a() {",                                          // 2
      "// What b does.",                                     // 3
      "// Long: one pass over the lanes; split, it would copy them.",
      "// More about b.",
      "void b() {",  // 6
      "// Long: not this one: a blank line follows.",
      "",
      "void c() {",  // 9
      "// Long:",    // 10: no reason given
      "void d() {",  // 11
      "/// Long: a doc comment, not the marker",
      "void e() {",  // 13
  };
  EXPECT_TRUE(hasLongReason(lines, 2));
  EXPECT_TRUE(hasLongReason(lines, 6));
  EXPECT_FALSE(hasLongReason(lines, 9));
  EXPECT_FALSE(hasLongReason(lines, 11));
  EXPECT_FALSE(hasLongReason(lines, 13));
  EXPECT_FALSE(hasLongReason(lines, 1));
}

TEST(CodeShapeHeuristic, IncludesAndLinks) {
  EXPECT_EQ(includedFolders("#include \"core/math.h\"\n  #  include \"mesh/mesh.h\"\n#include <tbb/tbb.h>\n"
                            "// #include \"grasp/contact.h\"\n#include \"local.h\"\n"),
            (std::set<std::string>{"core", "mesh"}));
  EXPECT_EQ(linkedLibraries("add_library(hf_render STATIC a.cpp)\n"
                            "target_link_libraries(hf_render PUBLIC hf_core hf_mesh  # not hf_grasp\n"
                            "  PRIVATE OpenImageIO::OpenImageIO $<LINK_ONLY:hf_image>\n"
                            "  INTERFACE hf_extra)\n"
                            "hf_target_defaults(hf_render)\n"
                            "TARGET_LINK_LIBRARIES(handfactory PRIVATE hf_app)\n"),
            (std::set<std::string>{"hf_core", "hf_mesh", "hf_image", "hf_extra", "hf_app"}));
}

// ---- the rules on the tree ----------------------------------------------------------------------

TEST(CodeShape, NoFileUnderSrcIsOver700Lines) {
  ASSERT_TRUE(fs::is_directory(kSourceDir / "src")) << kSourceDir;
  std::string violations;
  int count = 0;
  for (const fs::path& file : sourceFiles()) {
    const std::size_t lines = lineCount(readFile(file));
    if (lines > kMaxFileLines) {
      violations += "\n  " + inTree(file) + ": " + std::to_string(lines) + " lines";
      ++count;
    }
  }
  EXPECT_EQ(count, 0) << "rule a (no file under src/ over " << kMaxFileLines << " lines): " << count << " files over:" << violations;
}

TEST(CodeShape, NoFunctionUnderSrcIsOver120LinesWithoutAReason) {
  std::string violations;
  int count = 0;
  for (const fs::path& file : sourceFiles()) {
    if (!isCxx(file)) continue;
    const std::string source = readFile(file);
    const std::vector<std::string> lines = splitLines(source);
    for (const FunctionSpan& function : findFunctions(source)) {
      if (function.lines() <= kMaxFunctionLines || hasLongReason(lines, function.firstLine)) continue;
      violations += "\n  " + inTree(file) + ":" + std::to_string(function.firstLine) + ": " + function.name + " is " +
                    std::to_string(function.lines()) + " lines";
      ++count;
    }
  }
  EXPECT_EQ(count, 0) << "rule b (no function over " << kMaxFunctionLines << " lines without a '" << kReasonMarker
                      << "<reason>' line above it): " << count << " functions:" << violations;
}

TEST(CodeShape, EachStageLinksExactlyTheStagesItIncludes) {
  std::set<std::string> stages;  // the folders of src/ with a CMakeLists.txt
  for (const fs::directory_entry& entry : fs::directory_iterator(kSourceDir / "src"))
    if (entry.is_directory() && fs::exists(entry.path() / "CMakeLists.txt")) stages.insert(entry.path().filename().string());
  ASSERT_FALSE(stages.empty());
  std::string violations;
  int count = 0;
  for (const std::string& stage : stages) {
    const fs::path folder = kSourceDir / "src" / stage;
    std::set<std::string> included;  // as library names, hf_<stage>
    for (const fs::directory_entry& entry : fs::recursive_directory_iterator(folder)) {
      if (!entry.is_regular_file() || !isCxx(entry.path())) continue;
      const std::string source = readFile(entry.path());
      for (const std::string& other : includedFolders(source))
        if (other != stage && stages.count(other)) included.insert("hf_" + other);
      // core's TBB loop is a library of its own (hf_parallel), so that the stages that only take
      // a ParallelFor from their caller need not link TBB.
      if (source.find("#include \"core/tbb_parallel_for.h\"") != std::string::npos) included.insert("hf_parallel");
    }
    std::set<std::string> linked = linkedLibraries(readFile(folder / "CMakeLists.txt"));
    linked.erase("hf_" + stage);
    std::set<std::string> missing, extra;
    std::set_difference(included.begin(), included.end(), linked.begin(), linked.end(), std::inserter(missing, missing.end()));
    std::set_difference(linked.begin(), linked.end(), included.begin(), included.end(), std::inserter(extra, extra.end()));
    if (missing.empty() && extra.empty()) continue;
    violations += "\n  src/" + stage + "/: missing links (included, not linked): " + joined(missing) +
                  "; extra links (linked, not included): " + joined(extra);
    ++count;
  }
  EXPECT_EQ(count, 0) << "rule c (a stage links exactly the stages its sources include): " << count << " stages:" << violations;
}

}  // namespace
