#include "map/map.h"

#include <cassert>
#include <utility>

namespace darkslam::map {

void Map::add_keyframe(const KeyFramePtr& kf) {
  keyframes_[kf->id()] = kf;
  if (database_ && kf->has_bow()) database_->add(kf->id(), kf->bow());
}
void Map::add_point(const MapPointPtr& p) { points_[p->id()] = p; }
void Map::erase_keyframe(const KeyFrame* kf) {
  const auto it = keyframes_.find(kf->id());
  if (it == keyframes_.end()) return;
  if (database_) database_->erase(kf->id());
  retired_keyframes_.push_back(it->second);
  keyframes_.erase(it);
}
void Map::erase_point(const MapPoint* p) { points_.erase(p->id()); }

std::map<uint64_t, KeyFramePtr> Map::take_keyframes(const MapGuard& lock) {
  expect_held(lock, *this);
  if (database_) database_->clear();
  return std::exchange(keyframes_, {});
}
std::unordered_map<uint64_t, MapPointPtr> Map::take_points(const MapGuard& lock) {
  expect_held(lock, *this);
  return std::exchange(points_, {});
}

KeyFramePtr Map::keyframe(uint64_t id) const {
  const auto it = keyframes_.find(id);
  return it == keyframes_.end() ? nullptr : it->second;
}

}  // namespace darkslam::map
