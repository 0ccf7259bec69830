#include "slam/loop_detector.h"

#include <cassert>
#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <cmath>
#include <unordered_map>

#include "feature/matcher.h"
#include "geometry/sim3_solver.h"
#include "optimize/sim3_optimizer.h"
#include "slam/map_search.h"
#include "slam/place_recognition.h"

namespace darkslam::slam {

namespace {

using KeyframeCopy = VerificationCopy::Keyframe;

std::vector<uint8_t> has_point(const KeyframeCopy& kf) {
  std::vector<uint8_t> usable(kf.point_of.size(), 0);
  for (size_t i = 0; i < usable.size(); ++i) usable[i] = kf.point(i) >= 0;
  return usable;
}

// Points of kf1 projected into kf2 with S_2_1 (camera 1 to camera 2), matched to keypoints of
// kf2 that carry a point and are not `taken`: per point index of kf1, a keypoint of kf2 or -1.
// The expected pyramid level follows the distance ratio in kf1's units (|p_c2| / s_2_1).
std::vector<int> project_between(const VerificationCopy& copy, const KeyframeCopy& kf1, const KeyframeCopy& kf2,
                                 const Sim3& S_2_1, const std::vector<uint8_t>& skip1, std::vector<uint8_t> taken2,
                                 const geometry::PinholeCamera& camera, double radius, double nn_ratio) {
  const auto& f1 = *kf1.features;
  const auto& f2 = *kf2.features;
  for (size_t i = 0; i < taken2.size(); ++i) taken2[i] = taken2[i] || kf2.point(i) < 0;
  std::vector<feature::ProjectionQuery> queries;
  std::vector<size_t> from;
  const double log_sf = std::log(f2.levels.scale_factor);
  for (size_t i = 0; i < kf1.point_of.size(); ++i) {
    if (kf1.point(i) < 0 || skip1[i]) continue;
    const auto& p = copy.points[static_cast<size_t>(kf1.point(i))];
    const Vec3 p_c1 = kf1.T_c_w * p.geometry.p_w;
    const Vec3 p_c2 = S_2_1 * p_c1;
    if (p_c1.z() <= 0 || p_c2.z() <= 0) continue;
    feature::ProjectionQuery q;
    q.px = camera.project_undistorted(p_c2);
    if (!f2.bounds.contains(q.px)) continue;
    const double d1 = p_c1.norm(), d2 = p_c2.norm() / S_2_1.scale();
    q.level = f2.levels.clamp_level(f1.level(static_cast<int>(i)) +
                                    static_cast<int>(std::lround(std::log(d1 / d2) / log_sf)));
    q.descriptor = p.descriptor.data();
    queries.push_back(q);
    from.push_back(i);
  }
  feature::ProjectionSearchOptions so;
  so.radius = radius;
  so.levels_below = 1;
  so.levels_above = 1;
  so.max_distance = feature::TH_HIGH;
  so.nn_ratio = nn_ratio;
  const auto m = feature::search_by_projection(queries, f2, so, taken2);
  std::vector<int> out(kf1.point_of.size(), -1);
  for (size_t k = 0; k < m.size(); ++k) out[from[k]] = m[k];
  return out;
}

// ORB-SLAM2's SearchBySim3: more point-to-point matches between kf1 and kf2 by projecting each
// side's points into the other, kept when both directions agree. matched12[i1] = i2 or -1.
int search_by_sim3(const VerificationCopy& copy, const KeyframeCopy& kf1, const KeyframeCopy& kf2,
                   std::vector<int>& matched12, const Sim3& S_1_2, const geometry::PinholeCamera& camera,
                   double radius, double nn_ratio) {
  std::vector<uint8_t> skip1(kf1.point_of.size(), 0), taken2(kf2.point_of.size(), 0);
  for (size_t i = 0; i < skip1.size(); ++i) {
    if (matched12[i] >= 0) skip1[i] = 1, taken2[static_cast<size_t>(matched12[i])] = 1;
  }
  const auto m12 = project_between(copy, kf1, kf2, S_1_2.inverse(), skip1, taken2, camera, radius, nn_ratio);
  const auto m21 = project_between(copy, kf2, kf1, S_1_2, taken2, skip1, camera, radius, nn_ratio);
  int added = 0;
  for (size_t i1 = 0; i1 < skip1.size(); ++i1) {
    const int i2 = m12[i1];
    if (i2 < 0 || m21[static_cast<size_t>(i2)] != static_cast<int>(i1)) continue;
    matched12[i1] = i2;
    ++added;
  }
  return added;
}

// Copies a point once; returns its index.
size_t copy_point(VerificationCopy& copy, const map::MapPointPtr& p) {
  const auto [it, inserted] = copy.index.try_emplace(p.get(), copy.points.size());
  if (inserted) copy.points.push_back({p, p->geometry(), p->descriptor()});
  return it->second;
}

KeyframeCopy copy_keyframe(VerificationCopy& copy, const map::KeyFramePtr& kf) {
  KeyframeCopy c;
  c.keyframe = kf;
  c.T_c_w = kf->T_c_w();
  c.features = kf->features_ptr();
  c.bow_groups = kf->bow_groups_ptr();
  c.point_of.assign(kf->size(), -1);
  for (size_t i = 0; i < kf->size(); ++i) {
    const auto& p = kf->point(i);
    if (p && !p->bad()) c.point_of[i] = static_cast<int>(copy_point(copy, p));
  }
  return c;
}

}  // namespace

LoopDetector::LoopDetector(const geometry::PinholeCamera& camera, std::shared_ptr<const place::Vocabulary> vocabulary,
                           const LoopDetectorOptions& options)
    : camera_(camera), vocabulary_(std::move(vocabulary)), options_(options) {}

void LoopDetector::loop_closed_at(uint64_t keyframe_id) {
  last_loop_keyframe_ = keyframe_id;
  groups_.clear();
}

void LoopDetector::reset() {
  groups_.clear();
  last_loop_keyframe_.reset();
}

std::vector<map::KeyFramePtr> LoopDetector::detect(const map::MapGuard& lock, const map::Map& map,
                                                  const map::KeyFramePtr& kf) {
  map::expect_held(lock, map);
  if (!map.database() || !kf->has_bow() || kf->bad()) return {};
  if (static_cast<int>(map.n_keyframes()) < options_.min_keyframes) return {};
  if (last_loop_keyframe_ && kf->id() < *last_loop_keyframe_ + static_cast<uint64_t>(options_.keyframes_after_loop))
    return {};
  // The lowest score among the covisible keyframes is what a real revisit must beat.
  const std::vector<map::KeyFrame*> connected = kf->covisibles_with_weight(1);
  double min_score = 1.0;
  for (map::KeyFrame* n : connected) {
    if (n->has_bow()) min_score = std::min(min_score, vocabulary_->score(kf->bow(), n->bow()));
  }
  std::set<uint64_t> excluded{kf->id()};
  for (map::KeyFrame* n : connected) excluded.insert(n->id());
  place::QueryOptions q;
  q.min_common_words_ratio = options_.min_common_words_ratio;
  q.min_score = min_score;
  q.skip = [&excluded](place::KeyframeId id) { return excluded.count(id) != 0; };
  const std::vector<map::KeyFramePtr> candidates = grouped_candidates(lock, map, kf->bow(), q);
  if (candidates.empty()) {
    groups_.clear();
    return {};
  }
  // Covisibility consistency: a candidate's group (itself and its connected keyframes) shares a
  // keyframe with a group of the previous keyframe's candidates.
  std::vector<ConsistentGroup> current;
  std::vector<bool> continued(groups_.size(), false);
  std::vector<map::KeyFramePtr> accepted;
  for (const auto& cand : candidates) {
    ConsistentGroup group;
    group.keyframes.insert(cand->id());
    for (const auto& [n, w] : cand->connections()) group.keyframes.insert(n->id());
    bool consistent_with_some = false, enough = false;
    for (size_t g = 0; g < groups_.size(); ++g) {
      const auto& prev = groups_[g].keyframes;
      const bool shares = std::any_of(group.keyframes.begin(), group.keyframes.end(),
                                      [&prev](uint64_t id) { return prev.count(id) != 0; });
      if (!shares) continue;
      consistent_with_some = true;
      const int consistency = groups_[g].consistency + 1;
      if (!continued[g]) {
        current.push_back({group.keyframes, consistency});
        continued[g] = true;
      }
      // A group first seen counts 0, so k consecutive keyframes reach k - 1.
      if (consistency >= options_.consecutive_keyframes - 1 && !enough) {
        accepted.push_back(cand);
        enough = true;
      }
    }
    if (!consistent_with_some) current.push_back({group.keyframes, 0});
  }
  groups_ = std::move(current);
  return accepted;
}

VerificationCopy copy_for_verification(const map::MapGuard& /*lock: the proof*/, const map::KeyFramePtr& kf,
                                       const std::vector<map::KeyFramePtr>& candidates) {
  VerificationCopy copy;
  copy.current = copy_keyframe(copy, kf);
  for (const auto& cand : candidates) {
    if (!cand->bad() && cand->has_bow()) copy.candidates.push_back(copy_keyframe(copy, cand));
  }
  return copy;
}

void copy_neighbourhood(const map::MapGuard& /*lock: the proof*/, VerificationCopy& copy, size_t c) {
  // A bundle adjustment may have moved the map since the first copy: what the projection reads
  // is taken again, so that poses and points are of one moment (as one lock over the whole
  // verification gave). Camera-frame coordinates, which the Sim(3) relates, barely change.
  copy.current.T_c_w = copy.current.keyframe->T_c_w();
  copy.candidates[c].T_c_w = copy.candidates[c].keyframe->T_c_w();
  for (auto& p : copy.points) p.geometry = p.point->geometry(), p.descriptor = p.point->descriptor();
  // The loop side's points: those of the candidate and of its covisible keyframes.
  copy.neighbourhood.clear();
  const map::KeyFrame& cand = *copy.candidates[c].keyframe;
  std::vector<const map::KeyFrame*> loop_kfs{&cand};
  for (const auto& [n, w] : cand.connections()) loop_kfs.push_back(n);
  std::vector<uint8_t> seen;
  for (const map::KeyFrame* k : loop_kfs) {
    if (k->bad()) continue;
    for (const auto& p : k->points()) {
      if (!p || p->bad()) continue;
      const size_t j = copy_point(copy, p);
      if (j >= seen.size()) seen.resize(j + 1, 0);
      if (!seen[j]) seen[j] = 1, copy.neighbourhood.push_back(j);
    }
  }
}

std::optional<LoopMatch> LoopDetector::verify(VerificationCopy& copy, const NeighbourhoodCopier& fetch_neighbourhood,
                                              std::string& why) const {
  const Mat33 K = camera_.K();
  const optimize::PinholeIntrinsics intr{camera_.fx(), camera_.fy(), camera_.cx(), camera_.cy()};
  const KeyframeCopy& kf = copy.current;
  const auto& f1 = *kf.features;
  const auto usable1 = has_point(kf);
  auto position = [&copy](const KeyframeCopy& k, size_t i) -> const Vec3& {
    return copy.points[static_cast<size_t>(k.point(i))].geometry.p_w;
  };
  std::vector<std::string> notes;
  for (size_t ci = 0; ci < copy.candidates.size(); ++ci) {
    const KeyframeCopy& cand = copy.candidates[ci];
    const uint64_t cand_id = cand.keyframe->id();
    const auto& f2 = *cand.features;
    const auto usable2 = has_point(cand);
    feature::GroupMatchOptions go;
    go.nn_ratio = options_.bow_nn_ratio;
    const auto bow_matches = feature::match_by_groups(f1, *kf.bow_groups, f2, *cand.bow_groups, go, &usable1, &usable2);
    if (static_cast<int>(bow_matches.size()) < options_.min_bow_matches) {
      notes.push_back(fmt::format("kf {} (frame {}): {} BoW matches", cand_id, cand.keyframe->frame_index(),
                                  bow_matches.size()));
      continue;
    }
    // Correspondences in the two cameras' frames for the Sim(3) RANSAC.
    std::vector<geometry::Sim3Correspondence> corr;
    std::vector<feature::Match> used;
    for (const auto& m : bow_matches) {
      const size_t i1 = static_cast<size_t>(m.i1), i2 = static_cast<size_t>(m.i2);
      if (kf.point(i1) == cand.point(i2)) continue;  // already the same point: no information on the drift
      geometry::Sim3Correspondence c;
      c.p1_c = kf.T_c_w * position(kf, i1);
      c.p2_c = cand.T_c_w * position(cand, i2);
      c.px1 = f1.undistorted_px[i1];
      c.px2 = f2.undistorted_px[i2];
      c.max_err2_1 = 9.21 * f1.levels.sigma2[static_cast<size_t>(f1.level(m.i1))];
      c.max_err2_2 = 9.21 * f2.levels.sigma2[static_cast<size_t>(f2.level(m.i2))];
      corr.push_back(c);
      used.push_back(m);
    }
    geometry::Sim3RansacOptions ro;
    ro.min_inliers = options_.min_sim3_inliers;
    ro.seed = options_.seed + cand_id;
    const auto ransac = geometry::ransac_sim3(corr, K, ro);
    if (!ransac.ok) {
      notes.push_back(fmt::format("kf {} (frame {}): {} BoW matches, {} Sim3 RANSAC inliers", cand_id,
                                  cand.keyframe->frame_index(), corr.size(), ransac.n_inliers));
      continue;
    }
    // Guided matching with the hypothesis, then Sim(3) refinement on every match.
    std::vector<int> matched12(kf.point_of.size(), -1);
    for (size_t k = 0; k < used.size(); ++k) {
      if (ransac.inlier[k]) matched12[static_cast<size_t>(used[k].i1)] = used[k].i2;
    }
    Sim3 S_1_2 = ransac.S_1_2;
    search_by_sim3(copy, kf, cand, matched12, S_1_2, camera_, options_.sim3_search_radius_px, options_.guided_nn_ratio);
    std::vector<optimize::Sim3Match> sm;
    std::vector<size_t> sm_index;
    for (size_t i1 = 0; i1 < matched12.size(); ++i1) {
      if (matched12[i1] < 0) continue;
      const size_t i2 = static_cast<size_t>(matched12[i1]);
      optimize::Sim3Match m;
      m.p1_c = kf.T_c_w * position(kf, i1);
      m.p2_c = cand.T_c_w * position(cand, i2);
      m.px1 = f1.undistorted_px[i1];
      m.px2 = f2.undistorted_px[i2];
      m.inv_sigma2_1 = f1.levels.inv_sigma2[static_cast<size_t>(f1.level(static_cast<int>(i1)))];
      m.inv_sigma2_2 = f2.levels.inv_sigma2[static_cast<size_t>(f2.level(static_cast<int>(i2)))];
      sm.push_back(m);
      sm_index.push_back(i1);
    }
    const auto refined = optimize::optimize_sim3(S_1_2, sm, intr);
    if (refined.n_inliers < options_.min_sim3_inliers) {
      notes.push_back(fmt::format("kf {}: {} Sim3 RANSAC inliers, {} after refinement", cand_id, ransac.n_inliers,
                                  refined.n_inliers));
      continue;
    }
    fetch_neighbourhood(copy, ci);  // the caller locks; `cand` stays valid (no candidate is added)
    return accept(copy, cand, S_1_2, refined.n_inliers, [&] {
      std::vector<int> matched(kf.point_of.size(), -1);  // keypoint of kf -> point index
      for (size_t k = 0; k < sm.size(); ++k) {
        if (!refined.outlier[k]) matched[sm_index[k]] = cand.point(static_cast<size_t>(matched12[sm_index[k]]));
      }
      return matched;
    }(), why);
  }
  why = notes.empty() ? "no candidate left" : fmt::format("{}", fmt::join(notes, "; "));
  return std::nullopt;
}

std::optional<LoopMatch> LoopDetector::accept(const VerificationCopy& copy, const VerificationCopy::Keyframe& cand,
                                              const Sim3& S_1_2, int sim3_inliers, std::vector<int> matched,
                                              std::string& why) const {
  const KeyframeCopy& kf = copy.current;
  const auto& f1 = *kf.features;
  // The current keyframe's pose in the loop keyframe's world.
  LoopMatch loop;
  loop.keyframe = kf.keyframe;
  loop.loop_keyframe = cand.keyframe;
  loop.sim3_inliers = sim3_inliers;
  loop.S_c_w = S_1_2 * Sim3(cand.T_c_w);
  loop.T_c_w = kf.T_c_w;
  for (size_t j : copy.neighbourhood) loop.loop_points.push_back(copy.points[j].point);
  // More matches by projecting the loop side's points with the corrected pose (ORB-SLAM2's
  // SearchByProjection with Scw, radius 10).
  std::vector<uint8_t> taken(matched.size(), 0);
  std::set<int> have;
  for (size_t i = 0; i < matched.size(); ++i) {
    if (matched[i] >= 0) taken[i] = 1, have.insert(matched[i]);
  }
  const SE3 T_c_w = loop.S_c_w.to_se3();  // same pixels as S_c_w, centre in the loop's world
  std::vector<feature::ProjectionQuery> queries;
  std::vector<size_t> query_points;
  for (size_t j : copy.neighbourhood) {
    if (have.count(static_cast<int>(j))) continue;
    const auto& p = copy.points[j];
    const auto pred = predict_in_view(p.geometry, T_c_w, f1, camera_, 0.5);
    if (!pred) continue;
    queries.push_back(projection_query(p.descriptor, *pred, false));
    query_points.push_back(j);
  }
  feature::ProjectionSearchOptions so;
  so.radius = options_.search_radius_px;
  so.levels_below = 1;
  so.levels_above = 0;
  so.max_distance = feature::TH_LOW;
  so.nn_ratio = options_.guided_nn_ratio;
  const auto m = feature::search_by_projection(queries, f1, so, taken);
  for (size_t k = 0; k < m.size(); ++k) {
    if (m[k] >= 0) matched[static_cast<size_t>(m[k])] = static_cast<int>(query_points[k]);
  }
  loop.matched.assign(matched.size(), nullptr);
  for (size_t i = 0; i < matched.size(); ++i) {
    if (matched[i] >= 0) loop.matched[i] = copy.points[static_cast<size_t>(matched[i])].point, ++loop.matches;
  }
  if (loop.matches < options_.min_total_matches) {
    why = fmt::format("kf {}: {} Sim3 inliers but only {} matches after projection (need {})", cand.keyframe->id(),
                      sim3_inliers, loop.matches, options_.min_total_matches);
    return std::nullopt;  // as ORB-SLAM2: the best geometric candidate decides
  }
  return loop;
}

}  // namespace darkslam::slam
