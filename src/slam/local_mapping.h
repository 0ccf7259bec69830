// The local mapping thread (Mur-Artal et al. 2015, Sec. VI): takes keyframes from tracking
// through a queue, links them into the map, triangulates new points with covisible keyframes,
// fuses duplicates, runs local bundle adjustment and culls redundant keyframes.
//
// Messages, not shared guts: tracking only calls insert_keyframe(), accepts_keyframes(),
// queue_size() and interrupt_ba(); everything else happens on this thread under the map's one
// mutex, released while Ceres solves. Each processed keyframe goes on to the keyframe sink
// (loop closing). Loop closing pauses this thread with pause() / resume(): a request that the
// thread acknowledges between keyframes, once its queue is empty (ORB-SLAM2's RequestStop).
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <deque>
#include <functional>
#include <list>
#include <memory>
#include <mutex>
#include <thread>
#include <vector>

#include "geometry/camera.h"
#include "map/map.h"
#include "slam/options.h"

namespace darkslam::slam {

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

  // A new map (after a reset): waits until the queue is empty, then switches.
  void set_map(std::shared_ptr<map::Map> map);

  // Receives every keyframe once processed (and not culled), on this thread.
  using KeyframeSink = std::function<void(const std::shared_ptr<map::Map>&, const map::KeyFramePtr&)>;
  void set_keyframe_sink(KeyframeSink sink) { sink_ = std::move(sink); }

  void insert_keyframe(const map::KeyFramePtr& kf);
  // False while busy or while a pause is requested (tracking then makes no keyframe).
  bool accepts_keyframes() const { return !busy_.load() && pause_requests_.load() == 0; }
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

  MappingStats stats() const;

 private:
  void run();
  void process(const map::KeyFramePtr& kf);
  void link_keyframe(const map::KeyFramePtr& kf);
  void cull_recent_points(const map::KeyFrame& kf);
  void create_new_points(map::KeyFrame& kf);
  void fuse_with_neighbours(map::KeyFrame& kf);
  void local_bundle_adjustment(map::KeyFrame& kf);
  void cull_keyframes(map::KeyFrame& kf);
  bool has_new_keyframes() const;

  const SlamOptions& options_;
  const geometry::PinholeCamera& camera_;
  std::shared_ptr<map::Map> map_;

  mutable std::mutex queue_mutex_;
  std::condition_variable queue_cv_;
  std::condition_variable idle_cv_;
  std::deque<map::KeyFramePtr> queue_;
  bool stop_requested_ = false;
  bool processing_ = false;
  bool paused_ = false;
  bool running_ = false;
  std::condition_variable pause_cv_;
  std::atomic<int> pause_requests_{0};
  KeyframeSink sink_;
  std::atomic<bool> busy_{false};
  std::atomic<bool> abort_ba_{false};
  std::thread thread_;

  std::list<map::MapPointPtr> recent_points_;  // this thread only
  mutable std::mutex stats_mutex_;
  MappingStats stats_;
};

}  // namespace darkslam::slam
