#include "pipeline/stepper.h"

#include <spdlog/spdlog.h>

namespace darkslam::pipeline {

FrameStep Stepper::track(PreparedFrame& f, const RunClock& clock, const std::function<void()>& extracted) {
  FrameStep step;
  FrameTimes& times = step.times;
  if (frontend_.started()) times.pace_wait = pacer_.wait(frontend_.system(), f.t_ns);
  frontend_.extract(f);
  if (extracted) extracted();
  times.read = f.read_ms;
  times.enhance = f.enhance_ms;
  times.extract = f.extracted.extract_ms;
  const slam::FrameResult& r = step.result = frontend_.process(f);
  pacer_.tracked(r, f.t_ns);
  times.track = r.track_ms;
  // From arrival to tracked; the pacing wait and the map load (before the first frame) are not
  // the frame's latency.
  times.latency = 1000.0 * (clock.elapsed_s() - f.arrival_s) - times.pace_wait -
                  (recorder_.frames() == 0 ? frontend_.load_ms() : 0.0);
  recorder_.add(f, r, times, frontend_.loaded_map() && r.outcome.map_id == 0);
  if (!r.outcome.note.empty() && r.outcome.note != last_note_) {
    spdlog::debug("frame {}: {}", f.index, r.outcome.note);  // initialization progress, losses, new maps
    last_note_ = r.outcome.note;
  }
  return step;
}

}  // namespace darkslam::pipeline
