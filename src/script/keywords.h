// The words of the language that parser and resolver share.
#pragma once

#include <span>
#include <string_view>

namespace hf::script {

// Every built-in command, upper-case. User-defined commands may not take these names.
std::span<const std::string_view> builtinCommands();
bool isBuiltinCommand(std::string_view upperName);

}  // namespace hf::script
