#include "eval/tracking_states.h"

#include <fmt/format.h>

#include <set>

#include "io/text.h"

namespace darkslam::eval {

TrackingSummary summarize_states(const std::vector<io::FrameStateRecord>& records) {
  TrackingSummary s;
  s.frames = records.size();
  std::set<int> maps;
  for (size_t i = 0; i < records.size(); ++i) {
    const auto& r = records[i];
    switch (r.state) {
      case io::TrackingState::Ok:
        ++s.ok;
        if (!s.init_time_s) s.init_time_s = io::ns_to_s(r.t_ns - records.front().t_ns);
        s.untracked_end_s = io::ns_to_s(records.back().t_ns - r.t_ns);
        break;
      case io::TrackingState::Lost:
        ++s.lost;
        if (i > 0 && records[i - 1].state == io::TrackingState::Ok) ++s.losses;
        break;
      case io::TrackingState::NotInitialized: ++s.not_initialized; break;
      case io::TrackingState::RotationOnly: ++s.rotation_only; break;
    }
    if (r.map_id >= 0) maps.insert(r.map_id);
  }
  s.maps = maps.size();
  if (!records.empty()) s.duration_s = io::ns_to_s(records.back().t_ns - records.front().t_ns);
  return s;
}

std::string format_tracking(const TrackingSummary& s) {
  auto pct = [&](size_t n) { return s.frames ? 100.0 * static_cast<double>(n) / static_cast<double>(s.frames) : 0.0; };
  return fmt::format("tracking: {} frames, OK {:.1f}%, LOST {:.1f}%, NOT_INITIALIZED {:.1f}%{}; {}; {} lost, {} map{}\n",
                     s.frames, pct(s.ok), pct(s.lost), pct(s.not_initialized),
                     s.rotation_only ? fmt::format(", ROTATION_ONLY {:.1f}%", pct(s.rotation_only)) : "",
                     s.init_time_s ? fmt::format("initialized after {:.2f} s", *s.init_time_s) : "never initialized",
                     s.losses, s.maps, s.maps == 1 ? "" : "s");
}

nlohmann::ordered_json to_json(const TrackingSummary& s) {
  return {{"frames", s.frames},
          {"ok", s.ok},
          {"lost", s.lost},
          {"not_initialized", s.not_initialized},
          {"rotation_only", s.rotation_only},
          {"losses", s.losses},
          {"maps", s.maps},
          {"init_time_s", s.init_time_s ? nlohmann::ordered_json(*s.init_time_s) : nlohmann::ordered_json()}};
}

}  // namespace darkslam::eval
