#include "io/state_log.h"

#include <fmt/format.h>

#include "common/error.h"
#include "io/atomic_file.h"
#include "io/text.h"

namespace darkslam::io {

std::string to_string(TrackingState state) {
  switch (state) {
    case TrackingState::NotInitialized: return "NOT_INITIALIZED";
    case TrackingState::Ok: return "OK";
    case TrackingState::Lost: return "LOST";
    case TrackingState::RotationOnly: return "ROTATION_ONLY";
  }
  return "?";
}

TrackingState parse_tracking_state(const std::string& text) {
  if (text == "NOT_INITIALIZED") return TrackingState::NotInitialized;
  if (text == "OK") return TrackingState::Ok;
  if (text == "LOST") return TrackingState::Lost;
  if (text == "ROTATION_ONLY") return TrackingState::RotationOnly;
  fail("unknown tracking state '{}' (expected NOT_INITIALIZED, OK, LOST or ROTATION_ONLY)", text);
}

std::vector<FrameStateRecord> read_state_log(const std::filesystem::path& file) {
  LineReader reader(file);
  std::vector<FrameStateRecord> records;
  std::string line;
  while (reader.next(line)) {
    const auto f = LineReader::split(line, false);
    if (f.size() != 2 && f.size() != 3) {
      reader.fail(fmt::format("expected 'timestamp state [map_id]', got {} fields", f.size()));
    }
    FrameStateRecord r;
    r.t_ns = reader.to_seconds_ns(f[0], "timestamp");
    try {
      r.state = parse_tracking_state(std::string(f[1]));
    } catch (const Error& e) {
      reader.fail(e.what());
    }
    if (f.size() == 3) r.map_id = static_cast<int>(reader.to_int64(f[2], "map_id"));
    if (!records.empty() && r.t_ns <= records.back().t_ns) reader.fail("timestamp does not increase");
    records.push_back(r);
  }
  return records;
}

void write_state_log(const std::filesystem::path& file, const std::vector<FrameStateRecord>& records) {
  std::string out = "# timestamp state map_id\n";
  for (const auto& r : records) out += fmt::format("{} {} {}\n", format_seconds(r.t_ns), to_string(r.state), r.map_id);
  write_text_atomic(file, out);
}

}  // namespace darkslam::io
