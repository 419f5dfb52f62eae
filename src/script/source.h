// Script sources and locations: every token, command and diagnostic carries a FileLoc.
#pragma once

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
struct SourceFile {
  std::string displayPath;            // as given on the command line or resolved by INCLUDE
  std::filesystem::path path;         // the path used to open it
  std::string text;
  std::vector<std::size_t> lineStarts;  // byte offset of each line's first character
};

// Owns the text of every script file read in one run, so diagnostics can quote source lines.
class SourceManager {
 public:
  // Reads a file; nullopt (and `error` set) when it cannot be read. The returned reference is stable.
  const SourceFile* load(const std::filesystem::path& path, std::string* error);
  // Adds text that did not come from a file (tests, stdin); displayPath names it in messages.
  const SourceFile& addText(std::string displayPath, std::string text);

  // The text of the line `loc` points at, without its line break; empty if unknown.
  std::string_view lineText(const FileLoc& loc) const;
  const SourceFile* find(std::string_view displayPath) const;

 private:
  std::deque<SourceFile> files_;  // deque: references stay valid as files are added
};

}  // namespace hf::script
