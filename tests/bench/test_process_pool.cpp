// The benchmark's process pool: exit codes, crashes, hangs, the bound on concurrent children,
// stopping on request, log files.
#include <gtest/gtest.h>

#include <fmt/format.h>
#include <signal.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <fstream>
#include <thread>

#include "bench/process_pool.h"
#include "io/text.h"
#include "support/test_support.h"

using namespace darkslam;
using namespace darkslam::bench;
namespace fs = std::filesystem;

namespace {

ChildJob shell(const std::string& script, double timeout_s = 0.0) {
  ChildJob job;
  job.argv = {"/bin/sh", "-c", script};
  job.timeout_s = timeout_s;
  return job;
}

// Alive and not a zombie (an orphan's zombie waits for whoever reaps orphans here).
bool process_alive(pid_t pid) {
  std::ifstream in(fmt::format("/proc/{}/stat", pid));
  std::string stat;
  if (!std::getline(in, stat)) return false;
  const auto close = stat.rfind(')');
  return close == std::string::npos || close + 2 >= stat.size() || stat[close + 2] != 'Z';
}

}  // namespace

TEST(ProcessPool, ReportsTheExitCode) {
  const ChildResult r = run_child(shell("exit 3"));
  EXPECT_EQ(r.status, ChildStatus::Exited);
  EXPECT_EQ(r.exit_code, 3);
  EXPECT_EQ(describe(r), "exit 3");
}

TEST(ProcessPool, ACrashIsRecordedWithItsSignal) {
  const ChildResult r = run_child(shell("kill -SEGV $$"));
  EXPECT_EQ(r.status, ChildStatus::Signaled);
  EXPECT_EQ(r.signal, SIGSEGV);
  EXPECT_NE(describe(r).find("SIGSEGV"), std::string::npos) << describe(r);
}

TEST(ProcessPool, AHangIsKilledAfterItsTimeoutWithItsChildren) {
  test::TempDir dir;
  // The shell starts a grandchild in its process group: the timeout must end both.
  const ChildResult r =
      run_child(shell(fmt::format("sleep 120 & echo $! > '{}'; wait", (dir / "pid").string()), 0.5));
  EXPECT_EQ(r.status, ChildStatus::TimedOut);
  EXPECT_GE(r.wall_s, 0.5);
  const pid_t grandchild = static_cast<pid_t>(std::stol(io::read_file(dir / "pid")));
  bool gone = false;
  for (int i = 0; i < 200 && !gone; ++i) {  // it is reaped by init shortly after the kill
    gone = !process_alive(grandchild);
    if (!gone) std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  EXPECT_TRUE(gone) << "the grandchild " << grandchild << " survived the timeout";
}

TEST(ProcessPool, AChildIgnoringSigtermIsKilled) {
  PoolOptions options;
  options.kill_grace_s = 0.2;
  ChildResult result;
  run_pool({shell("trap '' TERM; while :; do sleep 0.05; done", 0.3)}, options,
           [&](size_t, const ChildResult& r) { result = r; });
  EXPECT_EQ(result.status, ChildStatus::TimedOut);
}

TEST(ProcessPool, AMissingProgramIsNotStarted) {
  ChildJob job;
  job.argv = {"/nonexistent/darkslam"};
  const ChildResult r = run_child(job);
  EXPECT_EQ(r.status, ChildStatus::SpawnFailed);
  EXPECT_NE(r.error.find("No such file"), std::string::npos) << r.error;
}

TEST(ProcessPool, NeverRunsMoreThanJobsAtOnce) {
  test::TempDir dir;
  fs::create_directories(dir / "running");
  std::vector<ChildJob> jobs;
  for (int i = 0; i < 6; ++i) {
    // Each child marks itself running, counts the running ones, and unmarks itself before it ends.
    jobs.push_back(shell(fmt::format("cd '{}' && mkdir running/{} && ls running | wc -l > count{} && sleep 0.2 && rmdir running/{}",
                                     dir.path().string(), i, i, i)));
  }
  PoolOptions options;
  options.jobs = 2;
  std::vector<size_t> done;
  const size_t ran = run_pool(jobs, options, [&](size_t index, const ChildResult& r) {
    EXPECT_EQ(r.status, ChildStatus::Exited);
    EXPECT_EQ(r.exit_code, 0);
    done.push_back(index);
  });
  EXPECT_EQ(ran, 6u);
  EXPECT_EQ(done.size(), 6u);
  int most = 0;
  for (int i = 0; i < 6; ++i) most = std::max(most, std::stoi(io::read_file(dir / fmt::format("count{}", i))));
  EXPECT_LE(most, 2);
  EXPECT_GE(most, 1);
}

TEST(ProcessPool, StopEndsTheRunningAndStartsNoMore) {
  std::vector<ChildJob> jobs(4, shell("sleep 120"));
  PoolOptions options;
  options.jobs = 2;
  std::atomic<int> started{0};
  options.on_start = [&](size_t) { ++started; };
  options.should_stop = [&] { return started >= 2; };
  std::vector<ChildStatus> statuses;
  const size_t ran = run_pool(jobs, options, [&](size_t, const ChildResult& r) { statuses.push_back(r.status); });
  EXPECT_EQ(ran, 2u);
  ASSERT_EQ(statuses.size(), 2u);
  for (auto s : statuses) EXPECT_EQ(s, ChildStatus::Interrupted);
}

TEST(ProcessPool, WritesStdoutAndStderrToTheLog) {
  test::TempDir dir;
  ChildJob job = shell("echo to-stdout; echo to-stderr >&2");
  job.log_file = dir / "child.log";
  const ChildResult r = run_child(job);
  ASSERT_EQ(r.status, ChildStatus::Exited);
  const std::string log = io::read_file(dir / "child.log");
  EXPECT_NE(log.find("to-stdout"), std::string::npos) << log;
  EXPECT_NE(log.find("to-stderr"), std::string::npos) << log;
}
