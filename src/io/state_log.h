// Per-frame tracking state log ("states.txt"), the companion of a per-frame trajectory: it tells
// scoring tools "no pose" (NOT_INITIALIZED, ROTATION_ONLY, LOST) apart from "not processed" (no line).
// Format: "# timestamp state map_id", one line per processed frame.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace darkslam::io {

// RotationOnly: not initialized, and the camera only rotated since the initialization's reference
// frame (its rotation is known, its position is not: no pose in the trajectory).
enum class TrackingState { NotInitialized, Ok, Lost, RotationOnly };

std::string to_string(TrackingState state);  // NOT_INITIALIZED, OK, LOST, ROTATION_ONLY
// Error for anything else.
TrackingState parse_tracking_state(const std::string& text);

struct FrameStateRecord {
  int64_t t_ns = 0;
  TrackingState state = TrackingState::NotInitialized;
  int map_id = -1;  // -1: no map yet
};

std::vector<FrameStateRecord> read_state_log(const std::filesystem::path& file);
void write_state_log(const std::filesystem::path& file, const std::vector<FrameStateRecord>& records);

}  // namespace darkslam::io
