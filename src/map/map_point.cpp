#include "map/map_point.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <stdexcept>
#include <vector>

#include "feature/matcher.h"
#include "map/keyframe.h"

namespace darkslam::map {

void MapPoint::erase_observation(KeyFrame* kf) {
  if (const auto it = observations_.find(kf); it != observations_.end()) observations_.erase(it);
  if (reference_ == kf) reference_ = observations_.empty() ? KeyFrameLink() : observations_.begin()->first;
}

size_t MapPoint::index_in(const KeyFrame* kf) const {
  const auto it = observations_.find(kf);
  if (it == observations_.end()) throw std::out_of_range("map point: not observed by that keyframe");
  return it->second;
}

void MapPoint::update_descriptor() {
  std::vector<const uint8_t*> descs;
  for (const auto& [kf, idx] : observations_) {
    if (kf->bad()) continue;
    descs.push_back(kf->features().descriptors.ptr<uint8_t>(static_cast<int>(idx)));
  }
  if (descs.empty()) return;
  const size_t n = descs.size();
  std::vector<int> dist(n * n, 0);
  for (size_t i = 0; i < n; ++i)
    for (size_t j = i + 1; j < n; ++j) dist[i * n + j] = dist[j * n + i] = feature::hamming256(descs[i], descs[j]);
  int best_median = 1 << 30;
  size_t best = 0;
  std::vector<int> row(n);
  for (size_t i = 0; i < n; ++i) {
    std::copy(dist.begin() + static_cast<long>(i * n), dist.begin() + static_cast<long>((i + 1) * n), row.begin());
    std::nth_element(row.begin(), row.begin() + static_cast<long>((n - 1) / 2), row.end());
    const int med = row[(n - 1) / 2];
    if (med < best_median) best_median = med, best = i;
  }
  std::memcpy(descriptor_.data(), descs[best], 32);
}

void MapPoint::update_normal_and_depth() {
  if (observations_.empty()) return;
  if (!reference_ || !observations_.count(reference_)) reference_ = observations_.begin()->first;
  Vec3 normal = Vec3::Zero();
  int n = 0;
  for (const auto& [kf, idx] : observations_) {
    const Vec3 dir = p_w_ - kf->centre_w();
    const double norm = dir.norm();
    if (norm > 0) normal += dir / norm, ++n;
  }
  if (n > 0) normal_ = normal / n;
  const size_t idx = observations_.at(reference_);
  const double dist = (p_w_ - reference_->centre_w()).norm();
  const auto& levels = reference_->features().levels;
  const int level = reference_->features().keypoints[idx].octave;
  max_distance_ = dist * levels.scale[static_cast<size_t>(level)];
  min_distance_ = max_distance_ / levels.scale[static_cast<size_t>(levels.n_levels - 1)];
}

int predict_pyramid_level(double level0_max_distance, double distance, double log_scale_factor, int n_levels) {
  if (distance <= 0) return 0;
  const int level = static_cast<int>(std::ceil(std::log(level0_max_distance / distance) / log_scale_factor));
  return std::clamp(level, 0, n_levels - 1);
}

void MapPoint::restore(const Derived& d, KeyFrame* reference) {
  descriptor_ = d.descriptor;
  normal_ = d.normal;
  min_distance_ = d.min_distance;
  max_distance_ = d.max_distance;
  n_visible_ = d.n_visible;
  n_found_ = d.n_found;
  reference_ = reference;
}

void MapPoint::set_bad() {
  bad_ = true;
  for (const auto& [kf, idx] : observations_) kf->erase_point(idx);
  observations_.clear();
  reference_ = KeyFrameLink();
}

void MapPoint::replace_with(const std::shared_ptr<MapPoint>& other) {
  if (!other || other.get() == this) return;
  auto observations = observations_;
  observations_.clear();
  bad_ = true;
  replaced_by_ = other;
  for (const auto& [kf, idx] : observations) {
    if (!other->is_in(kf)) {
      kf->set_point(idx, other);
      other->add_observation(kf, idx);
    } else {
      kf->erase_point(idx);  // the keyframe sees `other` through another keypoint already
    }
  }
  other->increase_found(n_found_);
  other->increase_visible(n_visible_);
  other->update_descriptor();
}

}  // namespace darkslam::map
