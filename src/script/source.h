// Script sources and locations: every token, command and diagnostic carries a FileLoc.
#pragma once

#include <cstdint>
#include <deque>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace hf::script {

// A position in a script: 1-based line and column (columns count bytes). `file` points into the
// SourceManager that loaded the file, so a FileLoc stays valid as long as that manager does.
struct FileLoc {
  std::string_view file;
  int line = 0;
  int col = 0;
};

// One loaded script file: its path as the user named it (for messages) and its whole text.
//
// Line ends: LF, CRLF and a lone CR (old Mac files) each end one line; LF CR is two. A UTF-8
// byte-order mark at the very start is not part of `text`, so columns count from after it.
struct SourceFile {
  std::string displayPath;            // as given on the command line or resolved by INCLUDE
  std::filesystem::path path;         // the path used to open it
  std::string text;                   // without a leading byte-order mark
  std::vector<std::uint32_t> lineStarts;  // byte offset of each line's first character; never empty

  // Line `index` (0-based) is text[lineStarts[index], lineEnd(index)): its line end excluded.
  std::size_t lineEnd(std::size_t index) const;
};

// The most script text one SourceManager reads from files: the script and every file it INCLUDEs,
// together (a file INCLUDEd twice counts twice). A real shot is a few hundred kilobytes.
inline constexpr std::uintmax_t kMaxScriptBytes = 256u << 20;

// Owns the text of every script file read in one run, so diagnostics can quote source lines.
class SourceManager {
 public:
  // Reads a regular file whole; null (and `error` set to why, in lower case: "is a directory", "is
  // not a regular file", "no such file", the system's reason such as "permission denied" or
  // "input/output error", or the size limit) when it cannot. A FIFO or device is refused without blocking. The
  // returned pointer stays valid as long as the manager.
  const SourceFile* load(const std::filesystem::path& path, std::string* error);
  // Adds text that did not come from a file (tests, stdin); displayPath names it in messages. The
  // same line ends and byte-order mark rules apply; no size limit below 4 GiB (std::length_error).
  const SourceFile& addText(std::string displayPath, std::string text);

  // The text of the line `loc` points at, without its line end; empty if unknown.
  std::string_view lineText(const FileLoc& loc) const;
  const SourceFile* find(std::string_view displayPath) const;

 private:
  std::deque<SourceFile> files_;  // deque: references stay valid as files are added
  std::uintmax_t bytesRead_ = 0;  // from files, towards kMaxScriptBytes
};

}  // namespace hf::script
