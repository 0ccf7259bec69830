// What a run's per-frame state log (io/state_log.h) says about it beside the trajectory: how
// long initialization took, how often tracking was lost, how many maps were started.
#pragma once

#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "io/state_log.h"

namespace darkslam::eval {

struct TrackingSummary {
  size_t frames = 0;
  size_t ok = 0;
  size_t lost = 0;
  size_t not_initialized = 0;
  size_t rotation_only = 0;           // before initialization, orientation known (io::TrackingState)
  size_t losses = 0;                  // OK -> LOST transitions
  size_t maps = 0;                    // distinct map ids
  std::optional<double> init_time_s;  // first OK frame minus first frame; none if never OK
  double duration_s = 0.0;            // last frame minus first frame
  std::optional<double> untracked_end_s;  // last frame minus the last OK frame; none if never OK
};

TrackingSummary summarize_states(const std::vector<io::FrameStateRecord>& records);
std::string format_tracking(const TrackingSummary& s);
nlohmann::ordered_json to_json(const TrackingSummary& s);

}  // namespace darkslam::eval
