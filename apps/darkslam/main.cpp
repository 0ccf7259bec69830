// darkslam: one executable, one subcommand per task. Exit codes: 0 success, 1 runtime error
// (bad input file, failed run), 2 usage error (unknown option, missing argument).
#include <spdlog/spdlog.h>

#include <cstdio>
#include <cstring>
#include <iostream>
#include <map>

#include <opencv2/core.hpp>
#ifdef DARKSLAM_SANITIZE_THREAD
#include <tbb/global_control.h>
#endif


#include "command.h"
#include "common/error.h"

int main(int argc, char** argv) {
  using namespace darkslam;
  // `darkslam [GLOBAL FLAGS] train-enhancer ARGS` is the trainer's, all of it: hand it over
  // before CLI11 sees ARGS (the global flags do not apply to it).
  int first = 1;
  while (first < argc && argv[first][0] == '-') ++first;
  if (first < argc && std::strcmp(argv[first], "train-enhancer") == 0) {
    try {
      app::exec_train_enhancer(argc - first + 1, argv + first - 1);
    } catch (const Error& e) {
      std::fprintf(stderr, "error: %s\n", e.what());
      return 1;
    }
  }
  CLI::App app{"DarkSLAM: monocular visual SLAM that keeps working in low light"};
  app.name("darkslam");
  app.require_subcommand(1);
  app.set_version_flag("--version", "darkslam 0.1.0");
  bool verbose = false;
  app.add_flag("-v,--verbose", verbose, "Debug logging");
  app.fallthrough();
  // Usage errors print the message and the (sub)command's help, then exit 2.
  app.failure_message(CLI::FailureMessage::help);

  std::map<CLI::App*, app::RunFn> runners;
  for (const auto& spec : app::registered_commands()) {
    CLI::App* sub = app.add_subcommand(spec.name, spec.help);
    runners[sub] = spec.setup(*sub);
  }

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    app.exit(e);  // prints the message and the usage of the failing (sub)command
    return 2;
  }

  spdlog::set_pattern("[%H:%M:%S.%e] %^%l%$ %v");
  spdlog::set_level(verbose ? spdlog::level::debug : spdlog::level::info);
#ifdef DARKSLAM_SANITIZE_THREAD
  // The ThreadSanitizer build only (scripts/check-sanitizers): TBB (our parallel_for and
  // parallel_invoke, and OpenCV's parallel_for_) hands tasks to its workers through atomics in
  // the uninstrumented libtbb that TSan cannot see, so every task would be reported as racing
  // with the thread that made it. One thread: tasks run on the caller. Our own threads (local
  // mapping, loop closing, global BA, the look-ahead) still run concurrently.
  tbb::global_control one_tbb_thread(tbb::global_control::max_allowed_parallelism, 1);
  cv::setNumThreads(0);
#endif
  try {
    for (auto& [sub, run] : runners) {
      if (sub->parsed()) return run();
    }
  } catch (const Error& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  } catch (const cv::Exception& e) {
    std::fprintf(stderr, "error (OpenCV): %s\n", e.what());
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }
  return 2;
}
