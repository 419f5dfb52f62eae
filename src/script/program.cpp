#include "script/program.h"

#include "script/diagnostics.h"

namespace hf::script {

int Program::findObject(std::string_view name) const {
  std::string upper = toUpper(name);
  for (std::size_t i = 0; i < objects.size(); ++i)
    if (toUpper(objects[i].name) == upper) return static_cast<int>(i);
  return -1;
}

}  // namespace hf::script
