#include "command.h"

#include <algorithm>

namespace darkslam::app {

namespace {
std::vector<CommandSpec>& registry() {
  static std::vector<CommandSpec> commands;
  return commands;
}
}  // namespace

Registration::Registration(std::string name, std::string help, SetupFn setup) {
  registry().push_back({std::move(name), std::move(help), std::move(setup)});
}

std::vector<CommandSpec> registered_commands() {
  auto commands = registry();
  std::sort(commands.begin(), commands.end(), [](const auto& a, const auto& b) { return a.name < b.name; });
  return commands;
}

}  // namespace darkslam::app
