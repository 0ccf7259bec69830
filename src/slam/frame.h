// One tracked image: its features, its pose once known, and the map points its keypoints matched.
// Owned by the tracking thread alone.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

#include "common/types.h"
#include "feature/frame_features.h"
#include "map/keyframe.h"
#include "map/map_point.h"
#include "slam/place_recognition.h"

namespace darkslam::slam {

struct Frame {
  size_t index = 0;
  int64_t t_ns = 0;
  std::shared_ptr<const feature::FrameFeatures> features;
  std::optional<SE3> T_c_w;
  std::vector<map::MapPointPtr> points;  // per keypoint; null when unmatched
  std::vector<bool> outlier;             // per keypoint; set by pose optimization
  map::KeyFramePtr reference_keyframe;
  std::shared_ptr<const BowData> bow;  // computed on demand (reference tracking, relocalization)

  Frame() = default;
  Frame(size_t frame_index, int64_t stamp_ns, std::shared_ptr<const feature::FrameFeatures> f)
      : index(frame_index), t_ns(stamp_ns), features(std::move(f)) {
    points.resize(features->size());
    outlier.assign(features->size(), false);
  }
  size_t size() const { return points.size(); }
  Vec3 centre_w() const { return T_c_w->inverse().translation(); }
  // Matched points that are not outliers.
  int n_inliers() const {
    int n = 0;
    for (size_t i = 0; i < points.size(); ++i) n += points[i] && !outlier[i];
    return n;
  }
  void clear_matches() {
    std::fill(points.begin(), points.end(), nullptr);
    std::fill(outlier.begin(), outlier.end(), false);
  }
};

}  // namespace darkslam::slam
