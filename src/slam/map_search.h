// Map-aware searches shared by tracking and local mapping: where a map point should appear in
// a camera (ORB-SLAM2's isInFrustum), projection queries for the feature matchers, and point
// fusion (ORBmatcher::Fuse). Reading a point needs its map locked; the functions that change the
// map take the lock (map::MapGuard).
#pragma once

#include <optional>
#include <vector>

#include "feature/frame_features.h"
#include "feature/matcher.h"
#include "geometry/camera.h"
#include "map/map.h"

namespace darkslam::slam {

struct PointPrediction {
  Vec2 px;            // undistorted pixel
  int level = 0;      // predicted pyramid level
  double view_cos = 1.0;
  double distance = 0.0;
};

// nullopt when the point is behind the camera, outside the undistorted image, outside its
// scale-invariance distance range or seen at more than acos(min_view_cos) from its mean
// viewing direction.
std::optional<PointPrediction> predict_in_view(const map::PointGeometry& point, const SE3& T_c_w,
                                               const feature::FrameFeatures& features,
                                               const geometry::PinholeCamera& camera, double min_view_cos = 0.5);
// The same for a point of the map (its map locked).
inline std::optional<PointPrediction> predict_in_view(const map::MapPoint& point, const SE3& T_c_w,
                                                      const feature::FrameFeatures& features,
                                                      const geometry::PinholeCamera& camera, double min_view_cos = 0.5) {
  return predict_in_view(point.geometry(), T_c_w, features, camera, min_view_cos);
}

// ORB-SLAM2's window factor for local-map search: 2.5 when seen almost head-on, 4 otherwise.
inline double view_radius_factor(double view_cos) { return view_cos > 0.998 ? 2.5 : 4.0; }

// The projection query for `point` where `pred` puts it; with_view_radius: the window widened by
// view_radius_factor (local-map searches), else the matcher's radius as it is.
// `descriptor` must outlive the query.
inline feature::ProjectionQuery projection_query(const map::Descriptor& descriptor, const PointPrediction& pred,
                                                 bool with_view_radius = true) {
  feature::ProjectionQuery q;
  q.px = pred.px;
  q.level = pred.level;
  q.descriptor = descriptor.data();
  if (with_view_radius) q.radius_factor = view_radius_factor(pred.view_cos);
  return q;
}
inline feature::ProjectionQuery projection_query(const map::MapPoint& point, const PointPrediction& pred,
                                                 bool with_view_radius = true) {
  return projection_query(point.descriptor(), pred, with_view_radius);
}

// Which of two duplicates survives a fusion: the one with more observations (local mapping), or
// always the projected one (loop closing keeps the loop side's points, ORB-SLAM2's Replace).
enum class FuseKeep { BetterObserved, Projected };

// Projects `points` into `kf`; for each, the best keypoint within radius * scale(level) px at
// the predicted level (or the one below), descriptor distance <= TH_LOW and reprojection
// chi-square below 5.991 sigma^2 either gets the point (new observation) or, if it already
// has a point, the two are merged into one (`keep`). Returns merges+adds.
int fuse_points(const map::MapGuard& lock, map::Map& map, map::KeyFrame& kf, const std::vector<map::MapPointPtr>& points,
                const geometry::PinholeCamera& camera, double radius = 3.0, FuseKeep keep = FuseKeep::BetterObserved);

// Loop closing and map merging: keypoint i of `kf` takes matched[i], the other side's point,
// where there is one. A point kf already had there is replaced by it (and leaves the map); an
// empty keypoint gains it as an observation. The other side's point survives.
void adopt_matched_points(const map::MapGuard& lock, map::Map& map, map::KeyFrame& kf, const std::vector<map::MapPointPtr>& matched);

}  // namespace darkslam::slam
