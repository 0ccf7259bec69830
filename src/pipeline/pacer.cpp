#include "pipeline/pacer.h"

#include "common/timer.h"

namespace darkslam::pipeline {

double MappingPacer::wait(slam::System& system, int64_t t_ns) {
  if (!since_) return 0;
  Stopwatch clock;
  if (t_ns > since_->t_ns) {
    const auto due = since_->wall + std::chrono::nanoseconds(t_ns - since_->t_ns);
    if (!system.wait_mapping_accepts_keyframes(due)) return clock.elapsed_ms();  // still busy: go on, as live
  }
  if (system.mapping_accepts_keyframes()) since_.reset();
  return clock.elapsed_ms();
}

void MappingPacer::tracked(const slam::FrameResult& result, int64_t t_ns) {
  if (enabled_ && result.outcome.new_keyframe) since_ = Insertion{std::chrono::steady_clock::now(), t_ns};
}

}  // namespace darkslam::pipeline
