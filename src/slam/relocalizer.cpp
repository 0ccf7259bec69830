#include "slam/relocalizer.h"

#include <fmt/format.h>

#include <algorithm>
#include <cassert>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>
#include <set>

#include "feature/matcher.h"
#include "geometry/opencv_pose.h"
#include "optimize/pose_optimizer.h"

namespace darkslam::slam {

namespace {

int optimize(Frame &frame, const geometry::PinholeCamera &camera) {
  std::vector<optimize::PoseObservation> obs;
  std::vector<size_t> index;
  const auto &f = *frame.features;
  for (size_t i = 0; i < frame.size(); ++i) {
    const auto &p = frame.points[i];
    if (!p || p->bad()) continue;
    obs.push_back(
        {p->position(), f.undistorted_px[i], f.levels.inv_sigma2[static_cast<size_t>(f.level(static_cast<int>(i)))]});
    index.push_back(i);
  }
  SE3 T = *frame.T_c_w;
  const auto r = optimize::optimize_pose(T, obs, {camera.fx(), camera.fy(), camera.cx(), camera.cy()});
  frame.T_c_w = T;
  for (size_t k = 0; k < index.size(); ++k) {
    if (r.outlier[k]) frame.points[index[k]].reset();
  }
  return r.n_inliers;
}

// More matches by projecting the points of the candidate and its best covisible
// keyframes with the estimated pose (ORB-SLAM2 projects the candidate's alone;
// its neighbours see the same place and add the points a dark, blurred first
// view misses).
int guided_search(Frame &frame, const map::KeyFrame &candidate, const geometry::PinholeCamera &camera, double radius,
                  int max_distance, int covisibles, double nn_ratio) {
  std::set<const map::MapPoint *> have;
  std::vector<uint8_t> taken(frame.size(), 0);
  for (size_t i = 0; i < frame.size(); ++i) {
    if (frame.points[i]) have.insert(frame.points[i].get()), taken[i] = 1;
  }
  std::vector<feature::ProjectionQuery> queries;
  std::vector<map::MapPointPtr> pts;
  std::vector<const map::KeyFrame *> kfs{&candidate};
  for (const map::KeyFrame *n : candidate.best_covisibles(static_cast<size_t>(covisibles)))
    if (!n->bad()) kfs.push_back(n);
  for (const map::KeyFrame *kf_ptr : kfs) {
    const map::KeyFrame &kf = *kf_ptr;
    for (size_t i = 0; i < kf.size(); ++i) {
      const auto &p = kf.point(i);
      if (!p || p->bad() || !have.insert(p.get()).second) continue;
      const Vec3 p_c = *frame.T_c_w * p->position();
      if (p_c.z() <= 0) continue;
      const Vec2 px = camera.project_undistorted(p_c);
      if (!frame.features->bounds.contains(px)) continue;
      const double dist = (p->position() - frame.centre_w()).norm();
      feature::ProjectionQuery q;
      q.px = px;
      q.level = p->predict_level(dist, std::log(frame.features->levels.scale_factor), frame.features->levels.n_levels);
      q.descriptor = p->descriptor().data();
      q.angle_deg = kf.features().angle(static_cast<int>(i));
      queries.push_back(q);
      pts.push_back(p);
    }
  }
  feature::ProjectionSearchOptions so;
  so.radius = radius;
  so.levels_below = 1;
  so.levels_above = 1;
  so.max_distance = max_distance;
  so.nn_ratio = nn_ratio;
  so.check_orientation = true;
  const auto m = feature::search_by_projection(queries, *frame.features, so, taken);
  int n = 0;
  for (size_t k = 0; k < m.size(); ++k)
    if (m[k] >= 0) frame.points[static_cast<size_t>(m[k])] = pts[k], ++n;
  return n;
}

}  // namespace

namespace {

struct Candidate {
  map::KeyFramePtr kf;
  std::vector<feature::Match> matches;
  // Its matches as PnP input, copied under the lock: map points and frame keypoints.
  std::vector<cv::Point3f> obj;
  std::vector<cv::Point2f> img;
  std::vector<std::pair<size_t, map::MapPointPtr>> pairs;
  // The PnP RANSAC's answer, found without the lock.
  bool found = false;
  cv::Mat rvec, tvec;
  std::vector<int> inliers;
};

// Keyframes that share enough descriptor matches with the frame, with their matches.
std::vector<Candidate> find_candidates(const map::MapGuard &lock, const Frame &frame, const map::Map &map,
                                       const RelocalizationOptions &ro) {
  std::vector<Candidate> candidates;
  const size_t max_candidates = static_cast<size_t>(ro.max_candidates);
  feature::GroupMatchOptions go;
  go.nn_ratio = ro.nn_ratio;
  auto usable_points = [](const map::KeyFrame &kf) {
    std::vector<uint8_t> usable(kf.size(), 0);
    for (size_t i = 0; i < kf.size(); ++i) usable[i] = kf.point(i) && !kf.point(i)->bad();
    return usable;
  };
  if (map.database() && frame.bow) {
    // ORB-SLAM2's candidates (the best of each covisibility group that scores
    // well), and then the keyframes with the best raw scores it may have
    // grouped away.
    std::vector<map::KeyFramePtr> kfs = relocalization_candidates(lock, map, frame.bow->bow);
    for (const auto &c : map.database()->query(frame.bow->bow, max_candidates)) {
      map::KeyFramePtr kf = map.keyframe(c.id);
      if (kf && !kf->bad() && std::find(kfs.begin(), kfs.end(), kf) == kfs.end()) kfs.push_back(kf);
    }
    for (const auto &kf : kfs) {
      if (!kf->has_bow()) continue;
      const auto usable = usable_points(*kf);
      auto m = feature::match_by_groups(kf->features(), kf->bow_groups(), *frame.features, frame.bow->groups, go,
                                        &usable, nullptr);
      if (static_cast<int>(m.size()) >= ro.min_candidate_matches) {
        Candidate c;
        c.kf = kf;
        c.matches = std::move(m);
        candidates.push_back(std::move(c));
      }
    }
  } else {
    feature::FeatureGroups g2;
    for (size_t i = 0; i < frame.size(); ++i) g2[0].push_back(static_cast<int>(i));
    for (const auto &[id, kf] : map.keyframes()) {
      if (kf->bad()) continue;
      const auto usable = usable_points(*kf);
      feature::FeatureGroups g1;
      for (size_t i = 0; i < kf->size(); ++i)
        if (usable[i]) g1[0].push_back(static_cast<int>(i));
      if (g1.empty()) continue;
      auto m = feature::match_by_groups(kf->features(), g1, *frame.features, g2, go, &usable, nullptr);
      if (static_cast<int>(m.size()) >= ro.min_candidate_matches) {
        Candidate c;
        c.kf = kf;
        c.matches = std::move(m);
        candidates.push_back(std::move(c));
      }
    }
    std::sort(candidates.begin(), candidates.end(),
              [](const auto &a, const auto &b) { return a.matches.size() > b.matches.size(); });
    if (candidates.size() > max_candidates) candidates.resize(max_candidates);
  }
  for (Candidate &c : candidates) {
    for (const auto &m : c.matches) {
      const auto &p = c.kf->point(static_cast<size_t>(m.i1));
      const Vec3 &X = p->position();
      const Vec2 &x = frame.features->undistorted_px[static_cast<size_t>(m.i2)];
      c.obj.emplace_back(static_cast<float>(X.x()), static_cast<float>(X.y()), static_cast<float>(X.z()));
      c.img.emplace_back(static_cast<float>(x.x()), static_cast<float>(x.y()));
      c.pairs.emplace_back(static_cast<size_t>(m.i2), p);
    }
  }
  return candidates;
}

// EPnP RANSAC of every candidate, seeded per candidate (the same answer as one at a time).
void solve_pnp(std::vector<Candidate> &candidates, const geometry::PinholeCamera &camera,
               const RelocalizationOptions &ro, uint64_t seed) {
  cv::Mat K;
  cv::eigen2cv(camera.K(), K);
  for (Candidate &c : candidates) {
    cv::setRNGSeed(static_cast<int>(seed));
    c.found = cv::solvePnPRansac(c.obj, c.img, K, cv::noArray(), c.rvec, c.tvec, false, ro.pnp_iterations,
                                 static_cast<float>(ro.pnp_error_px), ro.pnp_confidence, c.inliers,
                                 cv::SOLVEPNP_EPNP) &&
              static_cast<int>(c.inliers.size()) >= ro.pnp_min_inliers;
  }
}

// The candidate's RANSAC pose refined by pose optimization and guided searches; its inliers (0:
// not enough after RANSAC). Under the lock.
int refine(const map::MapGuard &lock, Frame &frame, const map::Map &map, const Candidate &c,
           const geometry::PinholeCamera &camera, const RelocalizationOptions &ro) {
  map::expect_held(lock, map);
  frame.clear_matches();
  frame.T_c_w = geometry::se3_from_rvec_tvec(c.rvec, c.tvec);
  for (int k : c.inliers) frame.points[c.pairs[static_cast<size_t>(k)].first] = c.pairs[static_cast<size_t>(k)].second;
  int n = optimize(frame, camera);
  if (n < ro.pnp_min_inliers) return 0;
  const int need = ro.min_inliers;
  if (n < need) {
    if (n + guided_search(frame, *c.kf, camera, ro.guided_radius_px, ro.guided_max_distance, ro.covisibles,
                          ro.guided_nn_ratio) >= need)
      n = optimize(frame, camera);
    if (n > ro.fine_min_inliers && n < need) {
      if (n + guided_search(frame, *c.kf, camera, ro.fine_radius_px, ro.fine_max_distance, ro.covisibles,
                            ro.guided_nn_ratio) >= need)
        n = optimize(frame, camera);
    }
  }
  return n;
}

}  // namespace

RelocalizationResult relocalize(Frame &frame, map::Map &map, const geometry::PinholeCamera &camera,
                                const SlamOptions &options, const PoseCheck &check) {
  RelocalizationResult res;
  const RelocalizationOptions &ro = options.relocalization;
  std::vector<Candidate> candidates;
  {
    const map::MapLock lock(map);
    candidates = find_candidates(lock, frame, map, ro);
  }
  if (candidates.empty()) {
    res.note = "relocalization: no keyframe shares enough matches";
    return res;
  }
  solve_pnp(candidates, camera, ro, options.seed);  // without the lock: copies only
  std::string rejected;
  const map::MapLock lock(map);
  for (const Candidate &c : candidates) {
    if (!c.found || c.kf->bad()) continue;  // (culled while the lock was free)
    const int n = refine(lock, frame, map, c, camera, ro);
    if (n < ro.min_inliers) continue;
    if (check) {
      if (std::string why = check(lock, *frame.T_c_w); !why.empty()) {
        rejected += fmt::format("; keyframe {} ({} inliers) rejected: {}", c.kf->id(), n, why);
        continue;
      }
    }
    res.ok = true;
    res.keyframe = c.kf;
    res.inliers = n;
    res.note = fmt::format("relocalized against keyframe {} with {} inliers", c.kf->id(), n);
    std::fill(frame.outlier.begin(), frame.outlier.end(), false);
    return res;
  }
  frame.clear_matches();
  res.note = fmt::format("relocalization failed ({} candidates){}", candidates.size(), rejected);
  return res;
}

}  // namespace darkslam::slam
