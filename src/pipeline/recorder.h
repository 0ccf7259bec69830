// What a run records per frame (states, light and features for diagnostics, stage timings) and
// the files it writes at the end: trajectory.txt, states.txt, diagnostics.txt, keyframes.txt,
// one trajectory per other map, and summary.json.
#pragma once

#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "io/state_log.h"
#include "pipeline/frame_source.h"
#include "pipeline/frontend.h"

namespace darkslam::pipeline {

// Per-frame timings in milliseconds.
struct FrameTimes {
  double read = 0;  // decoding the image from its file: before arrival, not in total or latency
  double enhance = 0, extract = 0, track = 0;
  double pace_wait = 0;  // waited for mapping before the frame (offline pacing): not frame time
  double latency = 0;    // from arrival to tracked, less the pacing wait
};

// What the run was, for summary.json (everything the recorder cannot see itself).
struct RunInfo {
  std::string dataset;
  uint64_t seed = 0;
  bool realtime = false;
  bool live = false;
  bool interrupted = false;
  std::string failure;  // a worker thread's exception that stopped the run (empty: none)
  bool lookahead = false;
  size_t frames_dropped = 0;
  size_t frames_blacked_out = 0;
  std::vector<Blackout> blackouts;
  double run_s = 0;
  size_t start_frame = 0;
  std::string load_map;
  bool localize_only = false;
  std::string save_map;
  std::optional<size_t> saved_bytes;
  double save_ms = 0;
};

class Recorder {
 public:
  void add(const PreparedFrame& frame, const slam::FrameResult& result, const FrameTimes& times,
           bool in_loaded_map);
  size_t frames() const { return states_.size(); }
  size_t tracked() const { return tracked_; }
  const std::vector<io::FrameStateRecord>& states() const { return states_; }

  // Writes every output into `out_dir` (after slam::System::finish()) and returns the summary.
  nlohmann::json write(const std::filesystem::path& out_dir, const Frontend& frontend, const RunInfo& info) const;
  // Per-stage timing summaries (median, mean, p95, count) of the frames so far.
  nlohmann::json frame_timings() const;

 private:
  struct Diagnostics {
    int64_t t_ns = 0;
    io::TrackingState state = io::TrackingState::NotInitialized;
    enhance::FrameLight light;
    size_t keypoints = 0;
    int inliers = 0;
  };
  void write_diagnostics(const std::filesystem::path& file) const;
  nlohmann::json summary(const Frontend& frontend, const RunInfo& info, const nlohmann::json& other_maps) const;

  std::vector<io::FrameStateRecord> states_;
  std::vector<Diagnostics> diagnostics_;
  std::vector<double> t_read_, t_enhance_, t_extract_, t_track_, t_total_, t_pace_, t_latency_;
  size_t tracked_ = 0;
  size_t localized_ = 0;  // tracked frames in the loaded map
  std::optional<int64_t> first_t_ns_, init_t_ns_;
};

}  // namespace darkslam::pipeline
