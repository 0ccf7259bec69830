// The calling thread's scheduling priority relative to the process: background threads (local
// mapping, loop closing, the global bundle adjustment) lower theirs so that a frame's tracking,
// and the pool threads its enhancement and extraction run on, get the cores first. On Linux this
// is the thread's nice value (setpriority on its thread id, which Linux applies per thread);
// raising a nice value needs no privilege, so it works for every user. Elsewhere it does nothing.
#pragma once

namespace darkslam {

// Adds `increment` (>= 0) to the calling thread's nice value, clamped at 19. Returns false,
// with errno set, where the system refused or has no per-thread priority; 0 does nothing.
bool lower_this_thread_priority(int increment);
// The calling thread's nice value (0 where there is no per-thread priority).
int this_thread_nice();

}  // namespace darkslam
