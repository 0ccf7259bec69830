// A bounded pool of child processes for the benchmark: each SLAM run (or matching experiment)
// is its own process, so a crash or a hang costs that run only. Children run in their own
// process group with stdout and stderr in a log file, die with the parent (PR_SET_PDEATHSIG),
// and are killed (SIGTERM, then SIGKILL) when they exceed their time limit or when the caller
// asks the pool to stop (Ctrl-C).
#pragma once

#include <cstddef>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "common/error.h"

namespace darkslam::bench {

// The user asked to stop (Ctrl-C) before anything could be recorded.
class Interrupted : public Error {
 public:
  using Error::Error;
};

struct ChildJob {
  std::vector<std::string> argv;     // argv[0] is the program (a path; PATH is not searched)
  std::filesystem::path log_file;    // stdout and stderr; empty: inherited
  double timeout_s = 0.0;            // wall-clock limit; 0: none
  bool own_process_group = true;     // false: stays in the caller's group (gets the terminal's Ctrl-C)
};

enum class ChildStatus {
  Exited,       // exit_code holds the status (0: success)
  Signaled,     // killed by a signal it did not catch (a crash: SIGSEGV, SIGABRT, ...)
  TimedOut,     // killed by the pool after timeout_s
  Interrupted,  // killed by the pool because it was asked to stop
  SpawnFailed,  // could not be started (error says why)
};
std::string to_string(ChildStatus status);  // "exited", "signaled", "timeout", "interrupted", "spawn-failed"

struct ChildResult {
  ChildStatus status = ChildStatus::SpawnFailed;
  int exit_code = -1;  // Exited only
  int signal = 0;      // Signaled only
  double wall_s = 0.0;
  std::string error;   // SpawnFailed only
};

// "SIGSEGV (Segmentation fault)".
std::string describe_signal(int signal);
// "exit 0", "killed by SIGSEGV (Segmentation fault)", "timed out after 12.0 s", ...
std::string describe(const ChildResult& result);

struct PoolOptions {
  size_t jobs = 2;                                 // children running at once
  double kill_grace_s = 3.0;                       // SIGTERM, then SIGKILL after this
  double poll_interval_s = 0.02;
  std::function<bool()> should_stop;               // polled; true: launch nothing more, stop the running
  std::function<void(size_t index)> before_start;  // about to launch (e.g. prepare its folder)
  std::function<void(size_t index)> on_start;      // a child was launched
};

// Runs `jobs` with at most options.jobs at a time, in the order given. on_done(index, result)
// is called in the calling thread as each child ends (in order of completion). Jobs not
// started because of should_stop() get no callback. Returns the number of jobs that ran.
size_t run_pool(const std::vector<ChildJob>& jobs, const PoolOptions& options,
                const std::function<void(size_t index, const ChildResult& result)>& on_done);

// One child, waited for (a convenience over run_pool).
ChildResult run_child(const ChildJob& job, const std::function<bool()>& should_stop = {});

}  // namespace darkslam::bench
