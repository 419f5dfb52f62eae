#include "script/parser.h"

namespace hf::script {

std::vector<RawCommand> parseCommands(const SourceFile& file, Diagnostics& diagnostics) {
  std::vector<RawCommand> commands;
  for (TokenLine& line : tokenize(file, diagnostics)) {
    RawCommand command;
    command.name = std::move(line.tokens.front());
    command.args.assign(std::make_move_iterator(line.tokens.begin() + 1), std::make_move_iterator(line.tokens.end()));
    command.endLoc = line.endLoc;
    commands.push_back(std::move(command));
  }
  return commands;
}

}  // namespace hf::script
