// darkslam train-enhancer ARGS: runs darkslam-train-enhancer (train/) with ARGS. The trainer
// links libtorch, so it is its own program, built only when libtorch-dev is installed
// (scripts/install-deps --train); the SLAM executable stays light without it.
#include <unistd.h>

#include <filesystem>
#include <vector>

#include "command.h"
#include "common/error.h"

namespace darkslam::app {

void exec_train_enhancer(int argc, char** argv) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::path self = fs::read_symlink("/proc/self/exe", ec);
  const fs::path trainer = self.parent_path() / "darkslam-train-enhancer";
  if (ec || !fs::is_regular_file(trainer, ec)) {
    fail("train-enhancer: this build has no trainer ({} does not exist): install libtorch-dev "
         "(scripts/install-deps --train) and build again (scripts/build)",
         trainer.string());
  }
  std::vector<char*> args;
  std::string name = trainer.string();
  args.push_back(name.data());
  for (int i = 2; i < argc; ++i) args.push_back(argv[i]);
  args.push_back(nullptr);
  ::execv(name.c_str(), args.data());
  fail("train-enhancer: cannot run {}", name);
}

namespace {

// Listed in `darkslam --help`; main() hands the arguments to exec_train_enhancer before parsing.
Registration reg{"train-enhancer",
                 "Train DarkSLAM's own low-light enhancer on unpaired images (darkslam train-enhancer --help)",
                 [](CLI::App& sub) -> RunFn {
                   sub.allow_extras();
                   return [] { return 2; };
                 }};

}  // namespace
}  // namespace darkslam::app
