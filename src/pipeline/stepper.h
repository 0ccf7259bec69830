// A prepared frame through the rest of the stages, as every driver takes it (pipeline::run,
// darkslam::System::track, bench_api): the pacing wait, extraction for the extractor tracking
// needs now, then a hook (where pipeline::run's look-ahead starts the next frame), tracking, the
// pacer's note of a new keyframe, the recorder's row, and the tracker's note in the debug log
// when it changed. Owns the pacer and the recorder of its run.
#pragma once

#include <functional>
#include <optional>
#include <string>

#include "pipeline/frontend.h"
#include "pipeline/pacer.h"
#include "pipeline/recorder.h"

namespace darkslam::pipeline {

struct FrameStep {
  slam::FrameResult result;
  FrameTimes times;
};

class Stepper {
 public:
  // pace: offline pacing to mapping (MappingPacer); off for live sources and inline mapping.
  Stepper(Frontend& frontend, bool pace) : frontend_(frontend), pacer_(pace) {}

  // What Frontend::prepare should extract the next frame for: nothing before the system exists
  // (it is made with the first frame), else the extractor tracking needs now.
  std::optional<bool> extract_ahead() const {
    return frontend_.started() ? std::optional<bool>(frontend_.system().initializing()) : std::nullopt;
  }
  // Tracks the frame; `extracted` runs once it is extracted and before it is tracked.
  FrameStep track(PreparedFrame& frame, const RunClock& clock, const std::function<void()>& extracted = {});

  const Recorder& recorder() const { return recorder_; }

 private:
  Frontend& frontend_;
  MappingPacer pacer_;
  Recorder recorder_;
  std::string last_note_;
};

}  // namespace darkslam::pipeline
