// The viewer's threads (the encoder, the HTTP server's) run behind SLAM: SCHED_BATCH, so that
// waking one does not preempt the tracking thread (the kernel's wake-up preemption otherwise
// hands the core to a thread that slept, for a millisecond or more), and at a nice value: +10
// for the server's, 0 for a thread that takes a lock SLAM's threads take too (the map's).
#pragma once

namespace darkslam::view {

// For the calling thread; once per thread (later calls return at once). Failing to change the
// priority only costs speed: it is logged at debug level.
void run_in_background(int nice = 10);

}  // namespace darkslam::view
