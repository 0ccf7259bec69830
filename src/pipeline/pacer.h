// Offline pacing. Offline runs take frames as fast as the tracker goes; while local mapping
// works on a keyframe, the driver instead hands frames on at their timestamps' pace (frame k no
// earlier than the keyframe's insertion + t_k - t_keyframe, sooner once mapping is done), as
// they would arrive from a camera: mapping gets the time per frame it would get live, not a
// starved fraction of it. Not for live sources or --realtime (the clock paces them) nor inline
// mapping (nothing runs beside tracking).
#pragma once

#include <chrono>
#include <optional>

#include "slam/system.h"

namespace darkslam::pipeline {

class MappingPacer {
 public:
  explicit MappingPacer(bool enabled) : enabled_(enabled) {}
  bool enabled() const { return enabled_; }
  // Before the frame stamped t_ns: waits until mapping takes keyframes again or the frame is
  // due. Returns the milliseconds waited (not frame time).
  double wait(slam::System& system, int64_t t_ns);
  // After the frame stamped t_ns: whether it handed a keyframe to mapping.
  void tracked(const slam::FrameResult& result, int64_t t_ns);

 private:
  struct Insertion {
    std::chrono::steady_clock::time_point wall;
    int64_t t_ns;
  };
  bool enabled_;
  std::optional<Insertion> since_;  // the last keyframe handed to a busy mapping
};

}  // namespace darkslam::pipeline
