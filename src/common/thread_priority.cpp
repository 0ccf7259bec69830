#include "common/thread_priority.h"

#include <algorithm>
#include <cerrno>

#ifdef __linux__
#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>
#endif

namespace darkslam {

#ifdef __linux__
namespace {
id_t this_thread_id() { return static_cast<id_t>(syscall(SYS_gettid)); }
}  // namespace

int this_thread_nice() {
  errno = 0;
  const int nice = getpriority(PRIO_PROCESS, this_thread_id());
  return errno == 0 ? nice : 0;
}

bool lower_this_thread_priority(int increment) {
  if (increment <= 0) return true;
  const int target = std::min(this_thread_nice() + increment, 19);
  return setpriority(PRIO_PROCESS, this_thread_id(), target) == 0;
}
#else
int this_thread_nice() { return 0; }
bool lower_this_thread_priority(int increment) {
  if (increment <= 0) return true;
  errno = ENOSYS;
  return false;
}
#endif

}  // namespace darkslam
