#include "slam/local_mapping.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <set>

#include "common/timer.h"
#include "feature/matcher.h"
#include "geometry/triangulation.h"
#include "slam/map_search.h"

namespace darkslam::slam {

LocalMapping::LocalMapping(const SlamOptions& options, const geometry::PinholeCamera& camera)
    : options_(options), camera_(camera) {}

LocalMapping::~LocalMapping() { stop(); }

void LocalMapping::start() {
  if (!options_.local_mapping_thread || worker_.threaded()) return;
  worker_.start([this](KeyframeMessage& m) {
    abort_ba_ = false;
    process(m);
  }, options_.background_thread_nice);
}

void LocalMapping::stop() { worker_.stop(); }

void LocalMapping::insert_keyframe(KeyframeMessage message) {
  if (!worker_.threaded()) {
    busy_inline_ = true;
    abort_ba_ = false;  // as the thread does per keyframe: a pause (loop closing) must not skip the rest
    process(message);
    busy_inline_ = false;
    return;
  }
  worker_.post(std::move(message));
  abort_ba_ = true;
}

size_t LocalMapping::queue_size() const { return worker_.queue_size(); }

bool LocalMapping::has_new_keyframes() const { return worker_.queue_size() > 0; }

void LocalMapping::wait_idle() { worker_.wait_idle(); }

bool LocalMapping::wait_accepts_keyframes(std::chrono::steady_clock::time_point deadline) {
  return worker_.wait_ready(deadline);
}

void LocalMapping::pause() {
  abort_ba_ = true;
  worker_.pause();
}

void LocalMapping::resume() { worker_.resume(); }

MappingStats LocalMapping::stats() const {
  std::lock_guard lock(stats_mutex_);
  return stats_;
}

void LocalMapping::process(KeyframeMessage& message) {
  if (message.map != map_) {
    map_ = message.map;
    recent_points_.clear();
  }
  if (!map_) return;
  const map::KeyFramePtr& kf = message.keyframe;
  link_keyframe(kf);
  cull_recent_points(*kf);
  create_new_points(*kf);
  if (!has_new_keyframes()) fuse_with_neighbours(*kf);
  if (!has_new_keyframes() && !abort_ba_) {
    bool enough;
    {
      const map::MapLock lock(*map_);
      enough = map_->n_keyframes() > 2;
    }
    if (enough) local_bundle_adjustment(*kf);
    cull_keyframes(*kf);
  }
  {
    std::lock_guard lock(stats_mutex_);
    ++stats_.keyframes_processed;
  }
  if (!sink_) return;
  bool culled;
  {
    const map::MapLock lock(*map_);
    culled = kf->bad();
  }
  if (!culled && sink_) sink_({map_, kf});
}

void LocalMapping::link_keyframe(const map::KeyFramePtr& kf_ptr) {
  map::KeyFrame& kf = *kf_ptr;
  const map::MapLock lock(*map_);
  for (size_t i = 0; i < kf.size(); ++i) {
    const map::MapPointPtr& p = kf.point(i);
    if (!p) continue;
    if (p->bad()) {
      kf.erase_point(i);
      continue;
    }
    if (!p->is_in(&kf)) {
      p->add_observation(&kf, i);
      p->update_normal_and_depth();
      p->update_descriptor();
    }
  }
  kf.update_connections(options_.min_covisibility_weight);
  map_->add_keyframe(kf_ptr);
}

}  // namespace darkslam::slam

namespace darkslam::slam {

void LocalMapping::cull_recent_points(const map::KeyFrame& kf) {
  const map::MapLock lock(*map_);
  int culled = 0;
  const auto probation = static_cast<uint64_t>(options_.probation_keyframes);
  for (auto it = recent_points_.begin(); it != recent_points_.end();) {
    const map::MapPointPtr& p = *it;
    const uint64_t age = kf.id() - p->first_keyframe_id();
    if (p->bad()) {
      it = recent_points_.erase(it);
    } else if (p->found_ratio() < options_.mapping_min_found_ratio ||
               (age + 1 >= probation && p->n_observations() <= options_.probation_min_observations)) {
      p->set_bad();
      map_->erase_point(p.get());
      ++culled;
      it = recent_points_.erase(it);
    } else if (age >= probation) {
      it = recent_points_.erase(it);  // survived its probation
    } else {
      ++it;
    }
  }
  std::lock_guard slock(stats_mutex_);
  stats_.points_culled += culled;
}

namespace {

struct NewPoint {
  size_t i1;
  map::KeyFrame* kf2;
  size_t i2;
  Vec3 p_w;
};

Mat34 projection_matrix(const Mat33& K, const SE3& T_c_w) { return K * T_c_w.matrix3x4(); }

}  // namespace

void LocalMapping::create_new_points(map::KeyFrame& kf) {
  // Snapshot under the lock; match and triangulate without it (a keyframe's features do not
  // change until it is culled, which frees them: the snapshot holds them).
  std::vector<map::KeyFrame*> neighbours;
  std::vector<std::shared_ptr<const feature::FrameFeatures>> features2;
  std::shared_ptr<const feature::FrameFeatures> features1;
  std::vector<SE3> poses;
  std::vector<double> median_depths;
  std::vector<std::vector<uint8_t>> usable2;
  std::vector<uint8_t> usable1;
  std::shared_ptr<const feature::FeatureGroups> groups1;
  std::vector<std::shared_ptr<const feature::FeatureGroups>> groups2;
  SE3 T1;
  {
    const map::MapLock lock(*map_);
    neighbours = kf.best_covisibles(static_cast<size_t>(options_.covisible_for_triangulation));
    T1 = kf.T_c_w();
    features1 = kf.features_ptr();
    groups1 = kf.bow_groups_ptr();
    usable1.resize(kf.size());
    for (size_t i = 0; i < kf.size(); ++i) usable1[i] = !kf.point(i);
    for (map::KeyFrame* n : neighbours) {
      poses.push_back(n->T_c_w());
      features2.push_back(n->features_ptr());
      groups2.push_back(n->bow_groups_ptr());
      median_depths.push_back(n->median_depth());
      std::vector<uint8_t> u(n->size());
      for (size_t i = 0; i < n->size(); ++i) u[i] = !n->point(i);
      usable2.push_back(std::move(u));
    }
  }
  const Mat33 K = camera_.K();
  const Mat33 Kinv = K.inverse();
  const feature::FrameFeatures& f1 = *features1;
  const auto& lv = f1.levels;
  const double ratio_factor = options_.triangulation_scale_factor * lv.scale_factor;
  const Vec3 O1 = T1.inverse().translation();
  const Mat34 P1 = projection_matrix(K, T1);
  const double max_cos_rays = std::cos(options_.triangulation_min_parallax_deg * M_PI / 180.0);
  std::vector<NewPoint> created;
  for (size_t n = 0; n < neighbours.size(); ++n) {
    if (n > 0 && has_new_keyframes()) break;
    const SE3& T2 = poses[n];
    const Vec3 O2 = T2.inverse().translation();
    const double baseline = (O2 - O1).norm();
    if (median_depths[n] <= 0 || baseline / median_depths[n] < options_.triangulation_min_baseline_ratio) continue;  // too little baseline
    const feature::FrameFeatures& f2 = *features2[n];
    const auto geo = feature::epipolar_geometry(T1, T2, K);
    feature::EpipolarSearchOptions so;
    so.nn_ratio = options_.triangulation_nn_ratio;
    // By words when both keyframes have their groups (a vocabulary is loaded), else every pair.
    const bool by_words = options_.triangulation_by_words && !groups1->empty() && !groups2[n]->empty();
    const auto matches = feature::search_epipolar(f1, f2, geo, so, &usable1, &usable2[n], by_words ? groups1.get() : nullptr,
                                                  by_words ? groups2[n].get() : nullptr);
    const Mat34 P2 = projection_matrix(K, T2);
    for (const auto& m : matches) {
      const size_t i1 = static_cast<size_t>(m.i1), i2 = static_cast<size_t>(m.i2);
      if (!usable1[i1]) continue;
      const Vec2& x1 = f1.undistorted_px[i1];
      const Vec2& x2 = f2.undistorted_px[i2];
      const Vec3 ray1 = T1.rotation().transpose() * (Kinv * x1.homogeneous());
      const Vec3 ray2 = T2.rotation().transpose() * (Kinv * x2.homogeneous());
      const double cos_rays = ray1.dot(ray2) / (ray1.norm() * ray2.norm());
      if (cos_rays >= max_cos_rays) continue;  // parallax too small to triangulate
      Vec3 X;
      if (!geometry::triangulate_dlt(P1, P2, x1, x2, X)) continue;
      const Vec3 c1 = T1 * X, c2 = T2 * X;
      if (c1.z() <= 0 || c2.z() <= 0) continue;
      const int l1 = f1.level(m.i1), l2 = f2.level(m.i2);
      if ((camera_.project_undistorted(c1) - x1).squaredNorm() > 5.991 * lv.sigma2[static_cast<size_t>(l1)]) continue;
      if ((camera_.project_undistorted(c2) - x2).squaredNorm() > 5.991 * lv.sigma2[static_cast<size_t>(l2)]) continue;
      const double d1 = (X - O1).norm(), d2 = (X - O2).norm();
      if (d1 == 0 || d2 == 0) continue;
      const double ratio_dist = d2 / d1;
      const double ratio_octave = lv.scale[static_cast<size_t>(l1)] / lv.scale[static_cast<size_t>(l2)];
      if (ratio_dist * ratio_factor < ratio_octave || ratio_dist > ratio_octave * ratio_factor) continue;
      created.push_back({i1, neighbours[n], i2, X});
      usable1[i1] = 0;
    }
  }
  int n_created = 0;
  {
    const map::MapLock lock(*map_);
    for (const auto& c : created) {
      if (kf.point(c.i1) || c.kf2->bad() || c.kf2->point(c.i2)) continue;
      auto p = std::make_shared<map::MapPoint>(map_->next_point_id(), c.p_w, kf.id());
      p->add_observation(&kf, c.i1);
      p->add_observation(c.kf2, c.i2);
      kf.set_point(c.i1, p);
      c.kf2->set_point(c.i2, p);
      p->update_descriptor();
      p->update_normal_and_depth();
      map_->add_point(p);
      recent_points_.push_back(p);
      ++n_created;
    }
    if (spdlog::should_log(spdlog::level::debug)) {
      std::vector<double> depth;
      for (const auto& c : created) depth.push_back((T1 * c.p_w).z());
      std::nth_element(depth.begin(), depth.begin() + static_cast<long>(depth.size() / 2), depth.end());
      spdlog::debug("keyframe {} (frame {}): {} new points of {} triangulated, median new depth {:.3f}, keyframe median depth {:.3f}",
                    kf.id(), kf.frame_index(), n_created, created.size(), depth.empty() ? 0.0 : depth[depth.size() / 2],
                    kf.median_depth());
    }
  }
  std::lock_guard slock(stats_mutex_);
  stats_.points_created += n_created;
}

void LocalMapping::fuse_with_neighbours(map::KeyFrame& kf) {
  const map::MapLock lock(*map_);
  std::vector<map::KeyFrame*> targets;
  map::KeyFrameSet seen{&kf};
  for (map::KeyFrame* n : kf.best_covisibles(static_cast<size_t>(options_.fuse_neighbours))) {
    if (n->bad() || !seen.insert(n).second) continue;
    targets.push_back(n);
    for (map::KeyFrame* n2 : n->best_covisibles(static_cast<size_t>(options_.fuse_second_neighbours))) {
      if (!n2->bad() && seen.insert(n2).second) targets.push_back(n2);
    }
  }
  // This keyframe's points into the neighbours...
  const std::vector<map::MapPointPtr> own = kf.points();
  for (map::KeyFrame* t : targets) fuse_points(lock, *map_, *t, own, camera_);
  // ...and the neighbours' points into this keyframe.
  std::vector<map::MapPointPtr> candidates;
  std::set<const map::MapPoint*> added;
  for (map::KeyFrame* t : targets) {
    for (const auto& p : t->points()) {
      if (p && !p->bad() && added.insert(p.get()).second) candidates.push_back(p);
    }
  }
  fuse_points(lock, *map_, kf, candidates, camera_);
  for (const auto& p : kf.points()) {
    if (p && !p->bad()) {
      p->update_descriptor();
      p->update_normal_and_depth();
    }
  }
  kf.update_connections(options_.min_covisibility_weight);
}

}  // namespace darkslam::slam

#include "optimize/bundle_adjuster.h"

namespace darkslam::slam {

void LocalMapping::local_bundle_adjustment(map::KeyFrame& kf) {
  Stopwatch clock;
  std::vector<map::KeyFrame*> kfs;              // optimized, then fixed
  std::vector<map::MapPointPtr> pts;
  std::vector<optimize::BAKeyframe> ba_kfs;
  std::vector<optimize::BAPoint> ba_pts;
  std::vector<optimize::BAObservation> ba_obs;
  std::vector<std::pair<map::KeyFrame*, map::MapPoint*>> obs_refs;
  {
    const map::MapLock lock(*map_);
    map::KeyFrameMap<size_t> kf_index;
    auto add_kf = [&](map::KeyFrame* k, bool fixed) {
      kf_index[k] = kfs.size();
      kfs.push_back(k);
      ba_kfs.push_back({k->T_c_w(), fixed || k->id() == 0});
    };
    add_kf(&kf, false);
    for (map::KeyFrame* n : kf.covisibles_with_weight(1)) {
      if (!n->bad()) add_kf(n, false);
    }
    std::map<map::MapPoint*, size_t> pt_index;
    for (size_t k = 0; k < kfs.size(); ++k) {
      for (const auto& p : kfs[k]->points()) {
        if (!p || p->bad() || pt_index.count(p.get())) continue;
        pt_index[p.get()] = pts.size();
        pts.push_back(p);
        ba_pts.push_back({p->position()});
      }
    }
    // Keyframes that see local points but are not local anchor the window.
    for (const auto& p : pts) {
      for (const auto& [k, idx] : p->observations()) {
        if (!k->bad() && !kf_index.count(k)) add_kf(k, true);
      }
    }
    for (size_t j = 0; j < pts.size(); ++j) {
      for (const auto& [k, idx] : pts[j]->observations()) {
        const auto it = kf_index.find(k);
        if (it == kf_index.end()) continue;
        const auto& f = k->features();
        const int level = f.level(static_cast<int>(idx));
        ba_obs.push_back({it->second, j, f.undistorted_px[idx], f.levels.inv_sigma2[static_cast<size_t>(level)]});
        obs_refs.emplace_back(k, pts[j].get());
      }
    }
  }
  if (ba_obs.empty()) return;
  optimize::BAOptions bo;
  bo.iterations_first = options_.local_ba_iterations;
  bo.solver = options_.ba_solver;
  bo.abort = &abort_ba_;
  const optimize::PinholeIntrinsics intr{camera_.fx(), camera_.fy(), camera_.cx(), camera_.cy()};
  const optimize::BAResult r = optimize::bundle_adjust(ba_kfs, ba_pts, ba_obs, intr, bo);
  {
    const map::MapLock lock(*map_);
    for (size_t k = 0; k < kfs.size(); ++k) {
      if (!ba_kfs[k].fixed && !kfs[k]->bad()) kfs[k]->set_pose(ba_kfs[k].T_c_w);
    }
    for (size_t j = 0; j < pts.size(); ++j) {
      if (!pts[j]->bad()) pts[j]->set_position(ba_pts[j].p_w);
    }
    for (size_t i = 0; i < ba_obs.size(); ++i) {
      if (!r.outlier[i]) continue;
      auto [k, p] = obs_refs[i];
      if (p->bad() || !p->is_in(k)) continue;
      k->erase_point(p);
      p->erase_observation(k);
      if (p->n_observations() < 2) {
        p->set_bad();
        map_->erase_point(p);
      }
    }
    for (const auto& p : pts) {
      if (!p->bad()) p->update_normal_and_depth();
    }
  }
  std::lock_guard slock(stats_mutex_);
  stats_.local_ba_ms.push_back(clock.elapsed_ms());
}

void LocalMapping::cull_keyframes(map::KeyFrame& kf) {
  const map::MapLock lock(*map_);
  const int kObsThreshold = options_.mapping_redundant_observers;
  int culled = 0;
  for (map::KeyFrame* k : kf.covisibles_with_weight(1)) {
    if (!k->parent() || k->bad() || !k->loop_edges().empty()) continue;  // a root (or not yet in the tree) stays
    int n_points = 0, redundant = 0;
    for (size_t i = 0; i < k->size(); ++i) {
      const auto& p = k->point(i);
      if (!p || p->bad()) continue;
      ++n_points;
      if (p->n_observations() <= kObsThreshold) continue;
      const int level = k->features().level(static_cast<int>(i));
      int seen_elsewhere = 0;
      for (const auto& [other, idx] : p->observations()) {
        if (other == k) continue;
        if (other->features().level(static_cast<int>(idx)) <= level + 1) ++seen_elsewhere;
        if (seen_elsewhere >= kObsThreshold) break;
      }
      if (seen_elsewhere >= kObsThreshold) ++redundant;
    }
    if (n_points > 0 && redundant > options_.mapping_redundant_share * n_points) {
      k->set_bad();
      map_->erase_keyframe(k);
      ++culled;
    }
  }
  std::lock_guard slock(stats_mutex_);
  stats_.keyframes_culled += culled;
}

}  // namespace darkslam::slam
