// The local mapping thread (Mur-Artal et al. 2015, Sec. VI): takes keyframes from tracking
// through a queue, links them into the map, triangulates new points with covisible keyframes,
// fuses duplicates, runs local bundle adjustment and culls redundant keyframes.
//
// Messages, not shared guts: tracking only calls insert_keyframe(), accepts_keyframes(),
// queue_size() and interrupt_ba(); everything else happens on this thread under the map's one
// mutex, released while Ceres solves. A message is a keyframe with its map (KeyframeMessage),
// the same message loop closing receives: each processed keyframe goes on to the keyframe sink.
// Loop closing pauses this thread with pause() / resume(): a request that the thread
// acknowledges between keyframes, once its queue is empty (ORB-SLAM2's RequestStop). The
// queue, pause and exception capture are Worker's (worker.h).
#pragma once

#include <atomic>
#include <chrono>
#include <functional>
#include <list>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "geometry/camera.h"
#include "map/map.h"
#include "slam/options.h"
#include "slam/worker.h"

namespace darkslam::slam {

// What tracking sends local mapping and local mapping sends loop closing: a keyframe and the
// map it belongs to.
struct KeyframeMessage {
  std::shared_ptr<map::Map> map;
  map::KeyFramePtr keyframe;
};

struct MappingStats {
  int keyframes_processed = 0;
  int points_created = 0;
  int points_culled = 0;
  int keyframes_culled = 0;
  std::vector<double> local_ba_ms;  // per local BA run
};

class LocalMapping {
 public:
  LocalMapping(const SlamOptions& options, const geometry::PinholeCamera& camera);
  ~LocalMapping();
  LocalMapping(const LocalMapping&) = delete;
  LocalMapping& operator=(const LocalMapping&) = delete;

  // Starts the thread (when options.local_mapping_thread), else keyframes are processed inline.
  void start();
  // Finishes the queued keyframes, then stops the thread.
  void stop();

  // Receives every keyframe once processed (and not culled), on this thread.
  using KeyframeSink = std::function<void(const KeyframeMessage&)>;
  void set_keyframe_sink(KeyframeSink sink) { sink_ = std::move(sink); }

  // Processed on the thread, or at once without one. A message of another map than the last
  // one's switches this thread to it.
  void insert_keyframe(KeyframeMessage message);
  // False while busy or while a pause is requested (tracking then makes no keyframe).
  bool accepts_keyframes() const { return !worker_.busy() && !worker_.pause_requested() && !busy_inline_; }
  // Blocks until accepts_keyframes() (true) or `deadline` (false); at once without a thread.
  bool wait_accepts_keyframes(std::chrono::steady_clock::time_point deadline);
  // Blocks until the thread has finished its queue and stopped between keyframes (at once
  // when there is no thread); it stays paused until every pause() is matched by a resume().
  void pause();
  void resume();
  size_t queue_size() const;
  // Asks a running local BA to stop early (a new keyframe is waiting).
  void interrupt_ba() { abort_ba_.store(true); }
  // Blocks until every queued keyframe has been processed.
  void wait_idle();
  // The thread's exception, if one ended it (the run must stop: see Worker).
  std::optional<std::string> failure() const { return worker_.failure(); }

  MappingStats stats() const;

 private:
  void process(KeyframeMessage& message);
  void link_keyframe(const map::KeyFramePtr& kf);
  void cull_recent_points(const map::KeyFrame& kf);
  void create_new_points(map::KeyFrame& kf);
  void fuse_with_neighbours(map::KeyFrame& kf);
  void local_bundle_adjustment(map::KeyFrame& kf);
  void cull_keyframes(map::KeyFrame& kf);
  bool has_new_keyframes() const;

  const SlamOptions& options_;
  const geometry::PinholeCamera& camera_;
  std::shared_ptr<map::Map> map_;  // the last message's map (this thread only)

  KeyframeSink sink_;
  std::atomic<bool> busy_inline_{false};  // processing a keyframe without a thread
  std::atomic<bool> abort_ba_{false};
  Worker<KeyframeMessage> worker_{"local mapping"};

  std::list<map::MapPointPtr> recent_points_;  // this thread only
  mutable std::mutex stats_mutex_;
  MappingStats stats_;
};

}  // namespace darkslam::slam
