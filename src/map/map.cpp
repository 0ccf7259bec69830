#include "map/map.h"

#include <fmt/format.h>

#include <stdexcept>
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
  // set_bad() unlinked it from the graph and fixed its parent and its pose relative to it; a
  // keyframe it refused (a map's root) would be freed while still linked.
  if (!kf->bad() || !kf->parent()) {
    throw std::logic_error(fmt::format("map {}: keyframe {} erased while still in the graph ({})", id_, kf->id(),
                                       kf->is_root() ? "the map's root" : "not set bad"));
  }
  if (database_) database_->erase(kf->id());
  retired_[kf->id()] = {kf->parent()->id(), kf->T_c_parent()};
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

std::unordered_map<uint64_t, RetiredKeyframe> Map::take_retired(const MapGuard& lock) {
  expect_held(lock, *this);
  return std::exchange(retired_, {});
}

void Map::adopt_retired(const MapGuard& lock, const std::unordered_map<uint64_t, RetiredKeyframe>& retired) {
  expect_held(lock, *this);
  retired_.insert(retired.begin(), retired.end());
}

std::optional<SE3> Map::pose_from(const MapGuard& lock, uint64_t id, const SE3& T_c_k) const {
  expect_held(lock, *this);
  SE3 T = T_c_k;
  // Parents have smaller ids than their children, so the climb ends.
  for (;;) {
    if (const auto it = keyframes_.find(id); it != keyframes_.end()) return T * it->second->T_c_w();
    const auto r = retired_.find(id);
    if (r == retired_.end()) return std::nullopt;
    T = T * r->second.T_c_parent;
    id = r->second.parent_id;
  }
}

KeyFramePtr Map::keyframe(uint64_t id) const {
  const auto it = keyframes_.find(id);
  return it == keyframes_.end() ? nullptr : it->second;
}

}  // namespace darkslam::map
