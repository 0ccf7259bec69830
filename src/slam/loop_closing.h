// The loop closing thread (Mur-Artal et al. 2015, Sec. VII; ORB-SLAM2's LoopClosing): takes
// every keyframe local mapping has processed, looks for a loop (slam/loop_detector.h) and, when
// one is verified, corrects it:
//   1. pauses local mapping (request / acknowledge) and aborts a running global BA;
//   2. moves the current keyframe's covisible group and its points to the loop's Sim(3),
//      fuses the duplicated points into the loop side's, links the new covisibility;
//   3. optimizes the essential graph in Sim(3) (slam/essential_graph.h) and resumes mapping;
//   4. starts a global bundle adjustment in a background thread (slam/global_ba.h), aborted
//      when the next loop comes, whose result is merged through the spanning tree.
// With options.local_mapping_thread false everything runs inline in the caller (deterministic).
//
// Tracking is not told: it keeps the last frame's pose relative to its reference keyframe, so
// the correction reaches it through the keyframe.
//
// Every keyframe is also looked for in the earlier maps of the run (those tracking gave up when
// it was lost); once found on consecutive keyframes, the earlier map is merged into the current
// one (slam/map_merging.h) and a global bundle adjustment follows.
#pragma once

#include <atomic>
#include <condition_variable>
#include <deque>
#include <memory>
#include <mutex>
#include <optional>
#include <thread>
#include <vector>

#include "geometry/camera.h"
#include "map/map.h"
#include "place/vocabulary.h"
#include "slam/local_mapping.h"
#include "slam/loop_detector.h"
#include "slam/map_merging.h"
#include "slam/options.h"

namespace darkslam::slam {

struct LoopClosureEvent {
  uint64_t keyframe_id = 0;
  uint64_t loop_keyframe_id = 0;
  size_t frame_index = 0;       // of the current keyframe
  size_t loop_frame_index = 0;  // of the loop keyframe
  int sim3_inliers = 0;
  int matches = 0;
  double scale = 1.0;  // of the correction S_corrected * S_before^-1 of the current keyframe
  double rotation_deg = 0;  // the rotation of that correction
  double turned_deg = 0;    // the camera's rotation from the loop keyframe to the current one
};

struct LoopStats {
  std::vector<LoopClosureEvent> loops;
  // Verified loops refused because their rotation correction exceeds what drift can explain
  // (SlamOptions::loop_max_rotation_share).
  std::vector<LoopClosureEvent> refused;
  std::vector<double> detect_ms;          // per keyframe: detection and, when a candidate, verification
  std::vector<double> lock_hold_ms;       // per keyframe: the longest hold of a map lock by this thread
  std::vector<double> correct_ms;         // per loop: the whole correction, essential graph included
  std::vector<double> essential_graph_ms; // per loop: the Ceres solve
  std::vector<double> global_ba_ms;       // per completed global BA: solve and merge
  int global_ba_completed = 0;
  int global_ba_aborted = 0;
  std::vector<MapMergeEvent> merges;       // earlier maps merged into the current one
  std::vector<double> merge_ms;            // per merge: the whole merge, essential graph included
};

class LoopClosing {
 public:
  LoopClosing(const SlamOptions& options, const geometry::PinholeCamera& camera, LocalMapping& mapping,
              std::shared_ptr<const place::Vocabulary> vocabulary);
  ~LoopClosing();
  LoopClosing(const LoopClosing&) = delete;
  LoopClosing& operator=(const LoopClosing&) = delete;

  // Starts the thread (when options.local_mapping_thread), else keyframes are handled inline.
  void start();
  // Local mapping's keyframe sink.
  void insert_keyframe(KeyframeMessage message);
  // Blocks until the queue is handled and no global BA runs.
  void wait_idle();
  // Stops the thread (after the queue) and waits for a running global BA.
  void stop();

  LoopStats stats() const;
  // The exception that ended the thread or a global BA, if one did (the run must stop).
  std::optional<std::string> failure() const;

 private:
  void process(const std::shared_ptr<map::Map>& map, const map::KeyFramePtr& kf);
  bool correct_loop(map::Map& map, const LoopMatch& loop);
  // Place recognition of `kf` in the earlier maps this thread has seen; merges the first found
  // when enough of kf's best covisible keyframes confirm it (ORB-SLAM3), or when it is found on
  // consecutive keyframes (a young map has few covisible keyframes): SlamOptions::merging.
  // True when a map was merged.
  bool try_merge(const std::shared_ptr<map::Map>& map, const map::KeyFramePtr& kf);
  void start_global_ba(const std::shared_ptr<map::Map>& map);
  void run_global_ba(const std::shared_ptr<map::Map>& map);
  void stop_global_ba();

  const SlamOptions& options_;
  const geometry::PinholeCamera& camera_;
  LocalMapping& mapping_;
  LoopDetector detector_;  // this thread only
  std::shared_ptr<map::Map> map_;  // the map of the last keyframe (this thread only)
  std::vector<std::weak_ptr<map::Map>> seen_maps_;  // every map a keyframe came from (this thread only)
  struct MergeStreak {
    int map_id = -1;
    int count = 0;
  };
  MergeStreak merge_streak_;  // this thread only
  double longest_hold_ms_ = 0;  // this thread only: of the keyframe in hand

  Worker<KeyframeMessage> worker_{"loop closing"};

  std::mutex gba_mutex_;  // guards gba_thread_ (started here, joined by wait_idle() too)
  std::thread gba_thread_;
  mutable std::mutex gba_failure_mutex_;
  std::optional<std::string> gba_failure_;
  std::atomic<bool> abort_gba_{false};

  mutable std::mutex stats_mutex_;
  LoopStats stats_;
};

}  // namespace darkslam::slam
