// Subcommand registry. A cmd_NAME.cpp defines
//   static darkslam::app::Registration reg{"NAME", "one-line help", setup};
// where setup(CLI::App& sub) declares the options and returns the function that runs the
// command (returning the process exit code). Runtime problems throw darkslam::Error (exit 1).
#pragma once

#include <CLI/CLI.hpp>

#include <functional>
#include <string>
#include <vector>

namespace darkslam::app {

using RunFn = std::function<int()>;
using SetupFn = std::function<RunFn(CLI::App& sub)>;

struct CommandSpec {
  std::string name;
  std::string help;
  SetupFn setup;
};

struct Registration {
  Registration(std::string name, std::string help, SetupFn setup);
};

// All registered commands, sorted by name.
std::vector<CommandSpec> registered_commands();

// `darkslam train-enhancer ARGS` replaces this process with darkslam-train-enhancer ARGS
// (cmd_train_enhancer.cpp); Error when this build has none.
[[noreturn]] void exec_train_enhancer(int argc, char** argv);

}  // namespace darkslam::app
