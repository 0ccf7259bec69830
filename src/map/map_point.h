// A 3D landmark: position, the keyframes that observe it, a representative descriptor, the mean
// viewing direction and the distance range over which ORB can detect it (scale invariance).
//
// Locking: every mutable field is guarded by the owning Map's mutex; the caller holds it (a
// map::MapLock). See map.h for the scheme.
#pragma once

#include <array>
#include <cstdint>
#include <map>
#include <memory>
#include <set>

#include "common/types.h"
#include "map/keyframe_link.h"

namespace darkslam::map {

class KeyFrame;

using Descriptor = std::array<uint8_t, 32>;

// Pyramid level at which a camera at `distance` should see a point that level 0 sees up to
// `level0_max_distance` (ORB-SLAM2's PredictScale).
int predict_pyramid_level(double level0_max_distance, double distance, double log_scale_factor, int n_levels);

// Where a point is and from where ORB can detect it, as a value: what predicting it in a view
// needs (slam::predict_in_view), also as a copy that a reader holds without the map lock.
struct PointGeometry {
  Vec3 p_w = Vec3::Zero();
  Vec3 normal = Vec3::Zero();        // mean viewing direction
  double min_distance = 0;           // the detection range, with ORB-SLAM2's 20% margins
  double max_distance = 0;
  double level0_max_distance = 0;    // without the margin: what the level prediction uses
  int predict_level(double distance, double log_scale_factor, int n_levels) const {
    return predict_pyramid_level(level0_max_distance, distance, log_scale_factor, n_levels);
  }
};

class MapPoint {
 public:
  MapPoint(uint64_t id, const Vec3& p_w, uint64_t first_keyframe_id) : id_(id), first_keyframe_id_(first_keyframe_id), p_w_(p_w) {}

  uint64_t id() const { return id_; }
  uint64_t first_keyframe_id() const { return first_keyframe_id_; }

  const Vec3& position() const { return p_w_; }
  void set_position(const Vec3& p_w) { p_w_ = p_w; }

  // keyframe -> index of the keypoint observing this point
  const KeyFrameLinkMap<size_t>& observations() const { return observations_; }
  // The index of kf's keypoint that observes this point; throws std::out_of_range when none.
  size_t index_in(const KeyFrame* kf) const;
  void add_observation(KeyFrame* kf, size_t index) { observations_[kf] = index; }
  void erase_observation(KeyFrame* kf);
  int n_observations() const { return static_cast<int>(observations_.size()); }
  bool is_in(const KeyFrame* kf) const { return observations_.count(kf) != 0; }

  // Recomputes the representative descriptor: the observation descriptor with the least median
  // Hamming distance to the others (Mur-Artal et al. 2015, Sec. III-C).
  void update_descriptor();
  const Descriptor& descriptor() const { return descriptor_; }

  // Mean viewing direction and the [min, max] detection distance from the reference keyframe.
  void update_normal_and_depth();
  const Vec3& normal() const { return normal_; }
  double min_distance() const { return 0.8 * min_distance_; }  // with ORB-SLAM2's 20% margins
  double max_distance() const { return 1.2 * max_distance_; }
  // Pyramid level at which a camera at `distance` should see this point.
  int predict_level(double distance, double log_scale_factor, int n_levels) const {
    return predict_pyramid_level(max_distance_, distance, log_scale_factor, n_levels);
  }
  PointGeometry geometry() const { return {p_w_, normal_, min_distance(), max_distance(), max_distance_}; }

  // Tracking statistics for culling: how often the point was predicted visible / matched.
  void increase_visible(int n = 1) { n_visible_ += n; }
  void increase_found(int n = 1) { n_found_ += n; }
  double found_ratio() const { return n_visible_ > 0 ? static_cast<double>(n_found_) / n_visible_ : 0.0; }

  KeyFrame* reference_keyframe() const { return reference_.get(); }

  // Every field the update_*() calls and tracking derive, as stored (raw distance bounds, before
  // the 20% margins): for saving a map and restoring it exactly (map_io).
  struct Derived {
    Descriptor descriptor{};
    Vec3 normal = Vec3::Zero();
    double min_distance = 0, max_distance = 0;
    int n_visible = 1, n_found = 1;
  };
  Derived derived() const { return {descriptor_, normal_, min_distance_, max_distance_, n_visible_, n_found_}; }
  // Sets the derived fields and the reference keyframe (one of the observations, or nullptr).
  void restore(const Derived& d, KeyFrame* reference);

  bool bad() const { return bad_; }
  // Detaches from every keyframe and marks the point bad (the Map erases it).
  void set_bad();
  // Moves this point's observations onto `other` (fusion); this point becomes bad.
  void replace_with(const std::shared_ptr<MapPoint>& other);
  const std::shared_ptr<MapPoint>& replaced_by() const { return replaced_by_; }

 private:
  uint64_t id_;
  uint64_t first_keyframe_id_;
  Vec3 p_w_;
  KeyFrameLinkMap<size_t> observations_;
  Descriptor descriptor_{};
  Vec3 normal_ = Vec3::Zero();
  double min_distance_ = 0, max_distance_ = 0;
  int n_visible_ = 1, n_found_ = 1;
  KeyFrameLink reference_;
  bool bad_ = false;
  std::shared_ptr<MapPoint> replaced_by_;
};

using MapPointPtr = std::shared_ptr<MapPoint>;

}  // namespace darkslam::map
