// A reader of the run as it goes (the live web viewer, src/view/live_view.h): pipeline::run
// calls it on the tracking thread twice per frame, so it must return at once; anything slow
// belongs on a thread of its own.
#pragma once

#include "pipeline/frontend.h"
#include "pipeline/stepper.h"

namespace darkslam::pipeline {

class FrameObserver {
 public:
  virtual ~FrameObserver() = default;
  // The frame is extracted and about to be tracked, and the next frame's preparation (the
  // look-ahead) has not started: its images are still its own (enhancers reuse their output
  // buffers), so this is where to copy them.
  virtual void on_extracted(const PreparedFrame& /*frame*/) {}
  // After frame `frame` was tracked with `step` (with a look-ahead, the next frame is being
  // prepared meanwhile); `system` may be read from this thread.
  virtual void on_frame(const PreparedFrame& frame, const FrameStep& step, const slam::System& system) = 0;
};

}  // namespace darkslam::pipeline
