// The SLAM system façade: ORB extraction, tracking (caller's thread), local mapping and loop
// closing (their own threads). Enhancement happens before, in the caller (see
// apps/darkslam/cmd_run.cpp), so each stage is timed on its own.
#pragma once

#include <chrono>
#include <memory>
#include <optional>

#include <opencv2/core/mat.hpp>

#include "common/error.h"
#include "feature/orb_extractor.h"
#include "geometry/camera.h"
#include "io/trajectory.h"
#include "map/map_io.h"
#include "place/vocabulary.h"
#include "slam/local_mapping.h"
#include "slam/loop_closing.h"
#include "slam/options.h"
#include "slam/tracking.h"

namespace darkslam::slam {

struct FrameResult {
  TrackOutcome outcome;
  std::optional<SE3> T_w_c;  // when outcome.state is OK
  size_t n_keypoints = 0;
  double extract_ms = 0;
  double track_ms = 0;
};

// A frame's ORB features, extracted ahead of tracking (System::extract): with the extractor
// for initialization (more features) or for tracking.
struct ExtractedFrame {
  std::shared_ptr<const feature::FrameFeatures> features;
  bool for_initialization = false;
  double extract_ms = 0;
};

// One map point as readers see it.
struct MapPointView {
  uint64_t id = 0;
  Vec3 p_w;              // position in the map's frame
  int observations = 0;  // keyframes that see it
};

struct MapSummary {
  int map_id = -1;
  size_t keyframes = 0;
  size_t points = 0;
};

// The global bundle adjustment at the end of a run, summed over the maps it adjusted.
struct FinalBaStats {
  int maps = 0;
  size_t keyframes = 0;
  size_t points = 0;
  double ms = 0;
};

// Thrown by System::process when a mapping thread has died (worker_failure()): the run cannot go
// on, but what was tracked up to there is sound and can still be written.
class WorkerFailed : public Error {
 public:
  using Error::Error;
};

class System {
 public:
  System(const geometry::PinholeCamera& camera, const SlamOptions& options);
  ~System();
  System(const System&) = delete;
  System& operator=(const System&) = delete;

  // One 8-bit gray frame (already enhanced). Frames must come in increasing time.
  FrameResult process(const cv::Mat& gray, int64_t t_ns, size_t index) { return process(gray, t_ns, index, {}); }
  // The same with its features extracted ahead (extract(), on another thread while the previous
  // frame was tracked); they are used when they came from the extractor this frame needs
  // (initializing() may have changed with the previous frame), else it is extracted again, so
  // that results do not depend on the look-ahead.
  FrameResult process(const cv::Mat& gray, int64_t t_ns, size_t index, ExtractedFrame extracted);
  // Whether the next frame needs the initialization extractor (the tracker is not initialized).
  bool initializing() const { return tracking_->initializing(); }
  // Whether local mapping would take a keyframe now (it is idle and not paused), and waiting for
  // that until `deadline` (false: still busy; at once without a mapping thread). For drivers
  // that pace offline frames to mapping (pipeline::MappingPacer).
  bool mapping_accepts_keyframes() const { return mapping_->accepts_keyframes(); }
  bool wait_mapping_accepts_keyframes(std::chrono::steady_clock::time_point deadline) {
    return mapping_->wait_accepts_keyframes(deadline);
  }
  // Extracts a frame's features (checks its size and type). Touches only the extractors: may run
  // on one other thread at a time while process() tracks the previous frame, but not while
  // process() extracts (that is, join it before calling process for its frame).
  ExtractedFrame extract(const cv::Mat& gray, size_t index, bool for_initialization);
  // Lets local mapping and loop closing finish their queues (and a running global bundle
  // adjustment) and stops them; then the final global bundle adjustment
  // (SlamOptions::final_ba_iterations) of every map with tracked frames.
  void finish();
  // The exception that stopped the local-mapping, loop-closing or global-BA thread, if one did:
  // process() then throws it, finish() skips the final adjustment, and a driver stops the run
  // and writes what it has.
  std::optional<std::string> worker_failure() const;
  // What that final adjustment did (zeros when it is off or did not run).
  const FinalBaStats& final_ba_stats() const { return final_ba_; }

  // Starts in the map saved in `file` (call before the first frame; see map/map_io.h): tracking
  // begins LOST in it and relocalizes with its keyframe database, rebuilt from the keyframes'
  // descriptors with this run's vocabulary. localize_only: no new keyframes, no local mapping,
  // no new maps. Error naming the file for a bad file, another camera or another vocabulary.
  map::MapFileInfo load_map(const std::filesystem::path& file, bool localize_only);
  // Writes the current map to `file` (after local mapping has finished its queue); returns the
  // file size in bytes.
  size_t save_map(const std::filesystem::path& file);

  // Poses of different maps live in different frames (and scales), so every trajectory is one
  // map's; a map merged into another (slam/map_merging.h) counts as that one, its frames with it. The run's trajectory map is the map that tracked the most frames (the later one on a
  // tie), leaving out maps given up as too small (Tracking::discarded). -1 before any frame
  // was tracked.
  int trajectory_map() const;
  // Maps that hold tracked frames and were not given up, in id order.
  std::vector<int> maps_with_frames() const;
  // Keyframe poses T_w_c of map `map_id` (default: trajectory_map()), in time order.
  io::Trajectory keyframe_trajectory(std::optional<int> map_id = std::nullopt) const;
  // One pose T_w_c per frame tracked in map `map_id` (default: trajectory_map()), and per frame
  // placed when the map initialized (its reference frame and the ROTATION_ONLY frames about it,
  // frames_placed_before_initialization), recomposed from its reference keyframe's pose now, so that loop closures and bundle adjustments after the
  // frame was tracked are reflected, and refined against the final map points
  // (SlamOptions::refine_frame_poses). After finish().
  io::Trajectory frame_trajectory(std::optional<int> map_id = std::nullopt) const {
    return frame_trajectory(map_id, options_.refine_frame_poses);
  }
  // The same with the refinement chosen here (false: recomposed poses only).
  io::Trajectory frame_trajectory(std::optional<int> map_id, bool refine) const;
  // Frames that entered the trajectory files when their map initialized, without being tracked:
  // the initialization's reference frame and the ROTATION_ONLY frames about it (the maps that
  // were not given up).
  size_t frames_placed_before_initialization() const;
  MapSummary current_map() const;
  // The points of map `map_id` (default: the current map) in id order, copied under its lock.
  std::vector<MapPointView> map_points(std::optional<int> map_id = std::nullopt) const;
  // The current map itself, for readers on other threads that copy it under its own mutex
  // (map::view_of: the live viewer). Ask from the thread that calls process().
  std::shared_ptr<const map::Map> current_map_ptr() const { return tracking_->map(); }
  size_t n_maps() const { return tracking_->maps().size(); }
  MappingStats mapping_stats() const { return mapping_->stats(); }
  // Whether loops are closed (option on and a vocabulary loaded), and what it did.
  bool loop_closing_enabled() const { return loop_closing_ != nullptr; }
  LoopStats loop_stats() const { return loop_closing_ ? loop_closing_->stats() : LoopStats{}; }
  std::optional<size_t> first_initialized_frame() const { return tracking_->first_initialized_frame(); }
  // The vocabulary in use (nullptr: none).
  const std::shared_ptr<const place::Vocabulary>& vocabulary() const { return vocabulary_; }

 private:
  geometry::PinholeCamera camera_;
  SlamOptions options_;
  std::shared_ptr<const place::Vocabulary> vocabulary_;
  feature::OrbExtractor extractor_;
  feature::OrbExtractor init_extractor_;
  std::unique_ptr<LocalMapping> mapping_;
  std::unique_ptr<LoopClosing> loop_closing_;  // null when disabled
  std::unique_ptr<Tracking> tracking_;
  struct TrackedFrame {
    int64_t t_ns;
    std::optional<uint64_t> reference;    // its reference keyframe's id (a culled one's too)
    SE3 T_c_r;
    std::shared_ptr<const map::Map> map;  // the map it was tracked in (for the matches' points)
    FrameMatchLog::Span matches;          // in match_log_; none unless refine_frame_poses
    bool placed = false;                  // not tracked: placed when its map initialized
  };
  // The map a frame's keyframes are in now (the map it was tracked in, or the one that map was
  // merged into) and the factor from the first map's lengths to that one's.
  struct MapNow {
    std::shared_ptr<const map::Map> map;
    double scale = 1.0;
  };
  static MapNow map_now(const std::shared_ptr<const map::Map>& tracked_in);
  bool counts(const TrackedFrame& f, int& map_id) const;  // false for frames of a map given up
  // T_c_w recomposed from the reference keyframe, then (refine_frame_poses) optimized against the
  // matched points' final positions when enough of them remain.
  // nullopt when the frame's map does not know its reference keyframe (it never entered it).
  std::optional<SE3> final_pose(const TrackedFrame& f, bool refine) const;
  void final_bundle_adjustment();
  std::vector<TrackedFrame> tracked_;
  // ROTATION_ONLY frames since the last map began: their rotation from the initialization's
  // reference frame. When that frame becomes a map's first keyframe, it and they enter the
  // trajectory: it at the origin, they at its position with their rotation
  // (place_frames_before_initialization); the others stay without a pose.
  struct RotationOnlyFrame {
    int64_t t_ns;
    size_t reference_frame;
    Mat33 R_c_ref;
  };
  std::vector<RotationOnlyFrame> rotation_only_;
  void place_frames_before_initialization(const map::KeyFrame& origin);
  FrameMatchLog match_log_;  // the tracked frames' matches, on disk
  FinalBaStats final_ba_;
  bool finished_ = false;
};

}  // namespace darkslam::slam
