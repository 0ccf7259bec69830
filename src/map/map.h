// The map: owner of keyframes and map points.
//
// Locking scheme (one lock, see ../shared/DESIGN.md): a single mutex guards every mutable field
// of the map, its keyframes and its points. Searches and solvers run on copies, not under it:
// tracking copies the last frame's, the reference keyframe's and the local map's points under
// it, searches and solves without it, and writes its counters back under it; relocalization and
// loop verification copy their candidates; local BA, global BA and the essential graph copy the
// problem out, solve without the lock and write the result back (snapshot -> solve -> merge),
// skipping entities that became bad meanwhile. Local mapping's point fusion and culling, and a
// loop's or merge's move of the map, change the map under it. Objects are shared_ptr-owned, so
// a reference kept by a frame or a copy stays valid after the map drops the object (it is then
// marked bad()).
#pragma once

#include <atomic>
#include <cassert>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <utility>
#include <unordered_map>
#include <vector>

#include "map/keyframe.h"
#include "map/map_point.h"
#include "place/keyframe_database.h"

namespace darkslam::map {

class Map;

// What the trajectory needs of a culled keyframe: its pose relative to its parent when it was
// culled (ORB-SLAM2's mTcp), and the parent. Poses kept relative to it are recomposed through
// these (Map::pose_from).
struct RetiredKeyframe {
  uint64_t parent_id = 0;
  SE3 T_c_parent;
};

// Proof that this thread holds a map's mutex. The only way to lock a map is to make a MapLock
// (or a TwoMapLock), and a function that needs the lock takes one (`const MapGuard&`), so the
// compiler checks what "the caller holds the map mutex" comments used to ask; holds() says
// which maps (asserted in debug builds). Keep it short-lived: copy what a solver needs under it,
// solve without it.
class MapGuard {
 public:
  virtual bool holds(const Map& map) const = 0;

 protected:
  MapGuard() = default;
  ~MapGuard() = default;
};

class MapLock final : public MapGuard {
 public:
  explicit MapLock(const Map& map);
  MapLock(const MapLock&) = delete;
  MapLock& operator=(const MapLock&) = delete;
  bool holds(const Map& map) const override { return map_ == &map; }

 private:
  const Map* map_;
  std::lock_guard<std::mutex> lock_;
};

// Both maps of a merge, locked at once in an order that cannot deadlock (std::scoped_lock).
class TwoMapLock final : public MapGuard {
 public:
  TwoMapLock(const Map& a, const Map& b);
  TwoMapLock(const TwoMapLock&) = delete;
  TwoMapLock& operator=(const TwoMapLock&) = delete;
  bool holds(const Map& map) const override { return &map == a_ || &map == b_; }

 private:
  const Map *a_, *b_;
  std::scoped_lock<std::mutex, std::mutex> lock_;
};

class Map {
 public:
  // Keyframe and point ids, shared by the maps of one run so that ids stay unique when maps are
  // merged (slam/map_merging.h).
  struct IdCounters {
    std::atomic<uint64_t> keyframe{0};
    std::atomic<uint64_t> point{0};
  };
  // n_words: the vocabulary's word count, 0 without a vocabulary (then there is no database).
  // ids: the run's counters (nullptr: this map's own).
  explicit Map(int id, size_t n_words = 0, std::shared_ptr<IdCounters> ids = nullptr)
      : id_(id),
        database_(n_words > 0 ? std::make_unique<place::KeyframeDatabase>(n_words) : nullptr),
        ids_(ids ? std::move(ids) : std::make_shared<IdCounters>()) {}
  const std::shared_ptr<IdCounters>& id_counters() const { return ids_; }
  int id() const { return id_; }
  // Bag-of-words index of this map's keyframes (internally locked), or nullptr.
  place::KeyframeDatabase* database() const { return database_.get(); }

  uint64_t next_point_id() { return ids_->point++; }
  uint64_t next_keyframe_id() { return ids_->keyframe++; }
  // The ids the next calls would hand out, without taking them; and setting them (a loaded map).
  uint64_t peek_next_point_id() const { return ids_->point.load(); }
  uint64_t peek_next_keyframe_id() const { return ids_->keyframe.load(); }
  void set_next_ids(uint64_t keyframe_id, uint64_t point_id) {
    ids_->keyframe = keyframe_id;
    ids_->point = point_id;
  }

  // Merging (slam/map_merging.h): the map this one's keyframes and points moved into, or
  // nullptr. Set under both maps' mutexes; an absorbed map stays empty.
  // merged_scale: lengths of this map times it are lengths of that one (poses kept relative to
  // this map's keyframes, in this map's units, are rescaled with it).
  std::shared_ptr<Map> merged_into() const { return merged_into_.lock(); }
  double merged_scale() const { return merged_scale_; }
  void set_merged_into(const std::shared_ptr<Map>& m, double scale) {
    merged_into_ = m;
    merged_scale_ = scale;
  }
  // Moves every keyframe, culled keyframe's entry and point out (for merging), leaving the map
  // empty.
  std::map<uint64_t, KeyFramePtr> take_keyframes(const MapGuard& lock);
  std::unordered_map<uint64_t, MapPointPtr> take_points(const MapGuard& lock);
  std::unordered_map<uint64_t, RetiredKeyframe> take_retired(const MapGuard& lock);
  void adopt_retired(const MapGuard& lock, const std::unordered_map<uint64_t, RetiredKeyframe>& retired);
  // T_c_w of a camera whose pose is T_c_k relative to keyframe `id`: through the culled
  // keyframes' poses relative to their parents up to one still in the map; nullopt when the map
  // never held `id`.
  std::optional<SE3> pose_from(const MapGuard& lock, uint64_t id, const SE3& T_c_k) const;
  size_t n_retired() const { return retired_.size(); }

  // A keyframe with its bag of words set also enters the database; erasing takes it out.
  void add_keyframe(const KeyFramePtr& kf);
  void add_point(const MapPointPtr& p);
  // A culled keyframe (after KeyFrame::set_bad) leaves the map; what the trajectory needs of it
  // stays in a small table (RetiredKeyframe), and the object is freed once nothing else holds it.
  void erase_keyframe(const KeyFrame* kf);
  void erase_point(const MapPoint* p);

  size_t n_keyframes() const { return keyframes_.size(); }
  size_t n_points() const { return points_.size(); }
  // Keyframes ordered by id (creation order).
  const std::map<uint64_t, KeyFramePtr>& keyframes() const { return keyframes_; }
  const std::unordered_map<uint64_t, MapPointPtr>& points() const { return points_; }
  KeyFramePtr keyframe(uint64_t id) const;

  // Reference points shown by tracking (those of the last local map).
  void set_reference_points(std::vector<MapPointPtr> points) { reference_points_ = std::move(points); }
  const std::vector<MapPointPtr>& reference_points() const { return reference_points_; }

 private:
  friend class MapLock;
  friend class TwoMapLock;
  int id_;
  std::unique_ptr<place::KeyframeDatabase> database_;
  mutable std::mutex mutex_;
  std::shared_ptr<IdCounters> ids_;
  std::weak_ptr<Map> merged_into_;
  double merged_scale_ = 1.0;
  std::map<uint64_t, KeyFramePtr> keyframes_;
  std::unordered_map<uint64_t, MapPointPtr> points_;
  std::unordered_map<uint64_t, RetiredKeyframe> retired_;  // culled keyframes, by id
  std::vector<MapPointPtr> reference_points_;
};

// Checks in debug builds that `lock` holds `map` (release builds: the type is the proof).
inline void expect_held([[maybe_unused]] const MapGuard& lock, [[maybe_unused]] const Map& map) {
  assert(lock.holds(map));
}

inline MapLock::MapLock(const Map& map) : map_(&map), lock_(map.mutex_) {}
inline TwoMapLock::TwoMapLock(const Map& a, const Map& b) : a_(&a), b_(&b), lock_(a.mutex_, b.mutex_) {}

}  // namespace darkslam::map
