#include "bench/process_pool.h"

#include <fcntl.h>
#include <fmt/format.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <optional>
#include <thread>

#include "common/error.h"

namespace darkslam::bench {

namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

struct Running {
  size_t index = 0;
  pid_t pid = -1;
  bool own_group = true;
  Clock::time_point start;
  std::optional<ChildStatus> kill_reason;  // TimedOut or Interrupted once the pool decided to kill it
  Clock::time_point term_sent;
  bool kill_sent = false;
};

void send(const Running& r, int sig) { ::kill(r.own_group ? -r.pid : r.pid, sig); }

// Forks and execs the job. Returns the child's pid, or -1 with `error` set. Everything the
// child needs is prepared before fork(): between fork and exec only async-signal-safe calls run.
pid_t spawn(const ChildJob& job, std::string& error) {
  if (job.argv.empty()) {
    error = "empty command";
    return -1;
  }
  std::vector<char*> argv;
  for (const auto& a : job.argv) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);

  int log_fd = -1;
  if (!job.log_file.empty()) {
    log_fd = ::open(job.log_file.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (log_fd < 0) {
      error = fmt::format("cannot create the log file {}: {}", job.log_file.string(), std::strerror(errno));
      return -1;
    }
  }
  const int null_fd = ::open("/dev/null", O_RDONLY | O_CLOEXEC);
  // exec failure is reported through a close-on-exec pipe: no bytes means exec succeeded.
  int pipe_fd[2];
  if (::pipe2(pipe_fd, O_CLOEXEC) != 0) {
    error = fmt::format("pipe: {}", std::strerror(errno));
    if (log_fd >= 0) ::close(log_fd);
    if (null_fd >= 0) ::close(null_fd);
    return -1;
  }
  const pid_t parent = ::getpid();
  const pid_t pid = ::fork();
  if (pid == 0) {
    if (job.own_process_group) ::setpgid(0, 0);
    ::prctl(PR_SET_PDEATHSIG, SIGKILL);
    if (::getppid() != parent) ::_exit(127);  // the parent died before prctl
    ::signal(SIGINT, SIG_DFL);
    ::signal(SIGTERM, SIG_DFL);
    if (null_fd >= 0) ::dup2(null_fd, STDIN_FILENO);
    if (log_fd >= 0) {
      ::dup2(log_fd, STDOUT_FILENO);
      ::dup2(log_fd, STDERR_FILENO);
    }
    ::execv(argv[0], argv.data());
    const int e = errno;
    [[maybe_unused]] const ssize_t n = ::write(pipe_fd[1], &e, sizeof e);
    ::_exit(127);
  }
  const int fork_errno = errno;
  ::close(pipe_fd[1]);
  if (log_fd >= 0) ::close(log_fd);
  if (null_fd >= 0) ::close(null_fd);
  if (pid < 0) {
    ::close(pipe_fd[0]);
    error = fmt::format("fork: {}", std::strerror(fork_errno));
    return -1;
  }
  if (job.own_process_group) ::setpgid(pid, pid);  // also here: no race with an early kill(-pid)
  int exec_errno = 0;
  ssize_t n;
  do {
    n = ::read(pipe_fd[0], &exec_errno, sizeof exec_errno);
  } while (n < 0 && errno == EINTR);
  ::close(pipe_fd[0]);
  if (n > 0) {
    int status;
    while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
    }
    error = fmt::format("cannot run {}: {}", job.argv[0], std::strerror(exec_errno));
    return -1;
  }
  return pid;
}

}  // namespace

std::string to_string(ChildStatus status) {
  switch (status) {
    case ChildStatus::Exited: return "exited";
    case ChildStatus::Signaled: return "signaled";
    case ChildStatus::TimedOut: return "timeout";
    case ChildStatus::Interrupted: return "interrupted";
    case ChildStatus::SpawnFailed: return "spawn-failed";
  }
  return "?";
}

std::string describe_signal(int signal) {
  const char* abbrev = ::sigabbrev_np(signal);
  const char* text = ::sigdescr_np(signal);
  return fmt::format("SIG{} ({})", abbrev ? abbrev : std::to_string(signal).c_str(), text ? text : "unknown signal");
}

std::string describe(const ChildResult& r) {
  switch (r.status) {
    case ChildStatus::Exited: return fmt::format("exit {}", r.exit_code);
    case ChildStatus::Signaled: return "killed by " + describe_signal(r.signal);
    case ChildStatus::TimedOut: return fmt::format("timed out after {:.1f} s", r.wall_s);
    case ChildStatus::Interrupted: return "interrupted";
    case ChildStatus::SpawnFailed: return "not started: " + r.error;
  }
  return "?";
}

size_t run_pool(const std::vector<ChildJob>& jobs, const PoolOptions& options,
                const std::function<void(size_t, const ChildResult&)>& on_done) {
  const size_t width = std::max<size_t>(1, options.jobs);
  std::vector<Running> running;
  size_t next = 0, ran = 0;
  bool stopping = false;
  while (next < jobs.size() || !running.empty()) {
    if (!stopping && options.should_stop && options.should_stop()) {
      stopping = true;
      for (auto& r : running) {
        if (!r.kill_reason) {
          r.kill_reason = ChildStatus::Interrupted;
          r.term_sent = Clock::now();
          send(r, SIGTERM);
        }
      }
    }
    while (!stopping && running.size() < width && next < jobs.size()) {
      const size_t index = next++;
      ++ran;
      std::string error;
      pid_t pid = -1;
      const Clock::time_point start = Clock::now();
      try {
        if (options.before_start) options.before_start(index);
        pid = spawn(jobs[index], error);
      } catch (const std::exception& e) {
        error = e.what();
      }
      if (pid < 0) {
        ChildResult result;
        result.status = ChildStatus::SpawnFailed;
        result.error = error;
        on_done(index, result);
        continue;
      }
      running.push_back({index, pid, jobs[index].own_process_group, start, std::nullopt, {}, false});
      if (options.on_start) options.on_start(index);
    }
    for (size_t i = 0; i < running.size();) {
      Running& r = running[i];
      int status = 0;
      const pid_t w = ::waitpid(r.pid, &status, WNOHANG);
      if (w == r.pid || (w < 0 && errno == ECHILD)) {
        ChildResult result;
        result.wall_s = seconds_since(r.start);
        const bool failed = w < 0 || WIFSIGNALED(status) || (WIFEXITED(status) && WEXITSTATUS(status) != 0);
        if (r.kill_reason && failed) {
          result.status = *r.kill_reason;  // a child that finished cleanly despite the kill keeps its result
        } else if (w < 0) {
          result.status = ChildStatus::SpawnFailed;
          result.error = "lost track of the child process";
        } else if (WIFSIGNALED(status)) {
          result.status = ChildStatus::Signaled;
          result.signal = WTERMSIG(status);
        } else {
          result.status = ChildStatus::Exited;
          result.exit_code = WEXITSTATUS(status);
        }
        const size_t index = r.index;
        running.erase(running.begin() + static_cast<std::ptrdiff_t>(i));
        on_done(index, result);
        continue;
      }
      const double timeout_s = jobs[r.index].timeout_s;
      if (!r.kill_reason && timeout_s > 0 && seconds_since(r.start) > timeout_s) {
        r.kill_reason = ChildStatus::TimedOut;
        r.term_sent = Clock::now();
        send(r, SIGTERM);
      }
      if (r.kill_reason && !r.kill_sent && seconds_since(r.term_sent) > options.kill_grace_s) {
        r.kill_sent = true;
        send(r, SIGKILL);
      }
      ++i;
    }
    if (stopping && running.empty()) break;
    if (!running.empty() || (!stopping && next < jobs.size())) {
      std::this_thread::sleep_for(std::chrono::duration<double>(options.poll_interval_s));
    }
  }
  return ran;
}

ChildResult run_child(const ChildJob& job, const std::function<bool()>& should_stop) {
  ChildResult out;
  PoolOptions options;
  options.jobs = 1;
  options.should_stop = should_stop;
  bool done = false;
  run_pool({job}, options, [&](size_t, const ChildResult& r) {
    out = r;
    done = true;
  });
  if (!done) out.status = ChildStatus::Interrupted;
  return out;
}

}  // namespace darkslam::bench
