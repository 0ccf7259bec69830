#include "slam/map_search.h"

#include <cmath>

namespace darkslam::slam {

std::optional<PointPrediction> predict_in_view(const map::PointGeometry& point, const SE3& T_c_w,
                                               const feature::FrameFeatures& f,
                                               const geometry::PinholeCamera& camera, double min_view_cos) {
  const Vec3 p_c = T_c_w * point.p_w;
  if (p_c.z() <= 0) return std::nullopt;
  PointPrediction pred;
  pred.px = camera.project_undistorted(p_c);
  if (!f.bounds.contains(pred.px)) return std::nullopt;
  const Vec3 centre = T_c_w.inverse().translation();
  const Vec3 ray = point.p_w - centre;
  pred.distance = ray.norm();
  if (pred.distance < point.min_distance || pred.distance > point.max_distance) return std::nullopt;
  pred.view_cos = ray.dot(point.normal) / pred.distance;
  if (pred.view_cos < min_view_cos) return std::nullopt;
  pred.level = point.predict_level(pred.distance, std::log(f.levels.scale_factor), f.levels.n_levels);
  return pred;
}

int fuse_points(const map::MapGuard& lock, map::Map& map, map::KeyFrame& kf, const std::vector<map::MapPointPtr>& points,
                const geometry::PinholeCamera& camera, double radius, FuseKeep keep) {
  map::expect_held(lock, map);
  const feature::FrameFeatures& f = kf.features();
  const SE3 T_c_w = kf.T_c_w();
  int fused = 0;
  std::vector<int> candidates;
  for (const auto& p : points) {
    if (!p || p->bad() || p->is_in(&kf)) continue;
    const auto pred = predict_in_view(*p, T_c_w, f, camera, 0.5);
    if (!pred) continue;
    const double r = radius * f.levels.scale[static_cast<size_t>(pred->level)];
    f.features_in_area(pred->px.x(), pred->px.y(), r, std::max(0, pred->level - 1), pred->level, candidates);
    int best = -1, best_dist = 256;
    for (int idx : candidates) {
      const int level = f.level(idx);
      const double e2 = (f.undistorted_px[static_cast<size_t>(idx)] - pred->px).squaredNorm() *
                        f.levels.inv_sigma2[static_cast<size_t>(level)];
      if (e2 > 5.991) continue;
      const int d = feature::hamming256(p->descriptor().data(), f.descriptor(idx));
      if (d < best_dist) best_dist = d, best = idx;
    }
    if (best < 0 || best_dist > feature::TH_LOW) continue;
    const map::MapPointPtr existing = kf.point(static_cast<size_t>(best));
    if (existing && !existing->bad()) {
      if (existing.get() == p.get()) continue;
      // The surviving point takes over the other one's observations.
      if (keep == FuseKeep::BetterObserved && existing->n_observations() >= p->n_observations()) {
        p->replace_with(existing);
        map.erase_point(p.get());
      } else {
        existing->replace_with(p);
        map.erase_point(existing.get());
      }
    } else {
      p->add_observation(&kf, static_cast<size_t>(best));
      kf.set_point(static_cast<size_t>(best), p);
    }
    ++fused;
  }
  return fused;
}

void adopt_matched_points(const map::MapGuard& lock, map::Map& map, map::KeyFrame& kf,
                          const std::vector<map::MapPointPtr>& matched) {
  map::expect_held(lock, map);
  for (size_t i = 0; i < kf.size() && i < matched.size(); ++i) {
    const map::MapPointPtr& other = matched[i];
    if (!other || other->bad()) continue;
    const map::MapPointPtr current = kf.point(i);
    if (current && !current->bad()) {
      if (current != other) {
        current->replace_with(other);
        map.erase_point(current.get());
      }
    } else if (!other->is_in(&kf)) {
      other->add_observation(&kf, i);
      kf.set_point(i, other);
      other->update_descriptor();
    }
  }
}

}  // namespace darkslam::slam
