// A reader of the run as it goes (the live web viewer, src/view/live_view.h): pipeline::run
// calls it on the tracking thread after every frame, so it must return at once; anything slow
// belongs on a thread of its own.
#pragma once

#include "pipeline/frontend.h"
#include "pipeline/stepper.h"

namespace darkslam::pipeline {

class FrameObserver {
 public:
  virtual ~FrameObserver() = default;
  // After frame `frame` was tracked with `step`; `system` may be read from this thread (its
  // map under the map's lock, e.g. slam::System::current_map_view()).
  virtual void on_frame(const PreparedFrame& frame, const FrameStep& step, const slam::System& system) = 0;
};

}  // namespace darkslam::pipeline
