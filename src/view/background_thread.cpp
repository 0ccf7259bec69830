#include "view/background_thread.h"

#include <pthread.h>
#include <sched.h>
#include <spdlog/spdlog.h>
#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace darkslam::view {

void run_in_background(int nice) {
  thread_local bool done = false;
  if (done) return;
  done = true;
  sched_param param{};
  param.sched_priority = 0;
  if (const int e = pthread_setschedparam(pthread_self(), SCHED_BATCH, &param); e != 0) {
    spdlog::debug("viewer: cannot make a thread SCHED_BATCH: {}", std::strerror(e));
  }
  // On Linux a thread's nice value is its own (setpriority on its thread id).
  const auto tid = static_cast<id_t>(::syscall(SYS_gettid));
  if (nice != 0 && ::setpriority(PRIO_PROCESS, tid, nice) != 0) {
    spdlog::debug("viewer: cannot lower a thread's priority: {}", std::strerror(errno));
  }
}

}  // namespace darkslam::view
