#include "slam/tracking.h"

#include <cassert>
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <map>
#include <unordered_set>

#include "common/error.h"
#include "common/stats.h"
#include "feature/matcher.h"
#include "optimize/bundle_adjuster.h"
#include "optimize/pose_optimizer.h"
#include "slam/map_search.h"
#include "slam/reference_pose.h"
#include "slam/relocalizer.h"

namespace darkslam::slam {

namespace {
optimize::PinholeIntrinsics intrinsics(const geometry::PinholeCamera& c) { return {c.fx(), c.fy(), c.cx(), c.cy()}; }

MotionBoundOptions motion_bound_options(const SlamOptions& o, const geometry::PinholeCamera& camera) {
  MotionBoundOptions m;
  m.speed_factor = o.relocalize_speed_factor;
  m.min_angle_rad = std::atan(0.5 * camera.width() / camera.fx());  // half the horizontal field of view
  m.max_sample_gap_s = o.search.speed_sample_max_gap_s;
  m.window_s = o.search.speed_window_s;
  m.depth_share = o.search.reach_depth_share;
  return m;
}
}  // namespace

Tracking::Tracking(const SlamOptions& options, const geometry::PinholeCamera& camera, LocalMapping& mapping,
                   std::shared_ptr<const place::Vocabulary> vocabulary)
    : options_(options),
      camera_(camera),
      mapping_(mapping),
      vocabulary_(std::move(vocabulary)),
      initializer_(options, camera),
      motion_bound_(motion_bound_options(options, camera)) {
  start_new_map("start");
}

void Tracking::start_new_map(const std::string& why) {
  const int id = static_cast<int>(maps_.size());
  if (map_ && map_->n_keyframes() == 0) {
    // Nothing was built in the current map: reuse it rather than count an empty map.
  } else {
    // Ids continue the run's counters (the first map's, a loaded map's): unique across maps.
    map_ = std::make_shared<map::Map>(id, vocabulary_ ? vocabulary_->n_words() : 0,
                                      maps_.empty() ? nullptr : maps_.front()->id_counters());
    maps_.push_back(map_);
  }
  mapping_.wait_idle();  // the old map's keyframes first; the next message carries the new map
  initializer_.reset();
  state_ = io::TrackingState::NotInitialized;
  velocity_.reset();
  reference_kf_.reset();
  last_kf_.reset();
  local_kfs_.clear();
  local_points_.clear();
  last_frame_ = Frame();
  lost_frames_ = 0;
  if (why != "start") spdlog::info("tracking: new map {} ({})", map_->id(), why);
}

PoseCheck Tracking::reachable(const map::Map& m, const Frame& frame) const {
  return [this, &m, t_ns = frame.t_ns](const map::MapGuard& lock, const SE3& T_c_w) {
    return motion_bound_.check(lock, m, T_c_w, t_ns);
  };
}

bool Tracking::return_to_lost_map(Frame& frame, TrackOutcome& out) {
  if (!lost_map_ || map_->n_keyframes() > 0 || !options_.relocalize) return false;
  ensure_bow(frame);
  const RelocalizationResult reloc = relocalize(frame, *lost_map_, camera_, options_, reachable(*lost_map_, frame));
  if (!reloc.ok) return false;
  // The new map holds nothing yet: give it up and continue in the lost one (kept in
  // returned_from_ until the local map confirms the relocalization).
  returned_from_ = map_;
  if (!maps_.empty() && maps_.back() == map_) maps_.pop_back();
  map_ = std::move(lost_map_);
  lost_map_.reset();
  mapping_.wait_idle();  // the old map's keyframes first; the next message carries the new map
  initializer_.reset();
  state_ = io::TrackingState::Ok;
  reference_kf_ = reloc.keyframe;
  last_reloc_frame_ = frame.index;
  velocity_.reset();
  out.note = fmt::format("back in map {} before the new one initialized: {}", map_->id(), reloc.note);
  return true;
}

void Tracking::remember_match_share(double share) {
  match_shares_.push_back(share);
  const size_t keep = static_cast<size_t>(std::max(static_cast<double>(options_.search.match_share_min_frames),
                                                   options_.search.match_share_seconds * options_.frame_rate_hz));
  while (match_shares_.size() > keep) match_shares_.pop_front();
}

std::string Tracking::unconfirmed_relocalization(double share) const {
  if (options_.relocalize_min_match_share <= 0 ||
      match_shares_.size() < static_cast<size_t>(options_.search.match_share_min_frames))
    return {};
  const double typical = median({match_shares_.begin(), match_shares_.end()});
  if (share >= options_.relocalize_min_match_share * typical) return {};
  return fmt::format("relocalization not confirmed by the local map: {:.0f}% of its points in view match, tracking "
                     "matched {:.0f}% (median of the last {} frames; need {}x that)",
                     100 * share, 100 * typical, match_shares_.size(), options_.relocalize_min_match_share);
}

void Tracking::abandon_relocalization(const Frame& frame, const std::string& why, TrackOutcome& out) {
  last_reloc_frame_.reset();
  velocity_.reset();
  if (returned_from_) {
    // Back to the new map that was waiting to initialize; the lost map stays lost.
    lost_map_ = map_;
    map_ = std::move(returned_from_);
    if (std::find(maps_.begin(), maps_.end(), map_) == maps_.end()) maps_.push_back(map_);
    mapping_.wait_idle();  // the old map's keyframes first; the next message carries the new map
    initializer_.reset();
    last_frame_ = Frame();
    state_ = io::TrackingState::NotInitialized;
  } else {
    // Still lost in this map: the frames keep counting towards a new map.
    state_ = io::TrackingState::Lost;
    if (static_cast<int>(frame.size()) > options_.init_min_keypoints) ++lost_frames_;
  }
  out.state = state_;
  out.map_id = map_->id();
  out.note = why;
}

void Tracking::adopt_map(std::shared_ptr<map::Map> m) {
  if (frames_seen_) fail("tracking: a map can only be loaded before the first frame");
  start_new_map("start");
  maps_.assign(1, m);
  loaded_map_ = m;
  map_ = std::move(m);
  mapping_.wait_idle();  // the old map's keyframes first; the next message carries the new map
  state_ = io::TrackingState::Lost;
  lost_frames_ = 0;
}

TrackOutcome Tracking::track(Frame frame) {
  TrackOutcome out;
  frames_seen_ = true;
  if (state_ == io::TrackingState::Lost) {
    RelocalizationResult reloc;
    ensure_bow(frame);
    bool may_relocalize = false;
    {
      const map::MapLock lock(*map_);
      // A young map of DarkSLAM.tracking.smallMapKeyframes (5) or fewer is rather started again
      // (ORB-SLAM2 resets); a loaded map is relocalized in whatever its size.
      const size_t small = static_cast<size_t>(options_.search.small_map_keyframes);
      may_relocalize = (options_.relocalize && map_->n_keyframes() > small) || map_ == loaded_map_;
    }
    if (may_relocalize) reloc = relocalize(frame, *map_, camera_, options_, reachable(*map_, frame));
    if (reloc.ok) {
      state_ = io::TrackingState::Ok;
      reference_kf_ = reloc.keyframe;
      last_reloc_frame_ = frame.index;
      velocity_.reset();
      out.note = reloc.note;
    } else {
      // Only frames relocalization could use count (a blackout's black frames do not).
      if (static_cast<int>(frame.size()) > options_.init_min_keypoints) ++lost_frames_;
      const double lost_s = lost_frames_ / options_.frame_rate_hz;
      const bool small_map =
          map_->n_keyframes() <= static_cast<size_t>(options_.search.small_map_keyframes) && map_ != loaded_map_;
      const bool no_relocalization = !options_.relocalize && map_ != loaded_map_;
      if (!localize_only_ && (small_map || no_relocalization || lost_s > options_.lost_seconds_before_new_map)) {
        if (small_map && map_->n_keyframes() > 0) discarded_maps_.insert(map_->id());
        lost_map_ = small_map ? nullptr : map_;
        start_new_map(small_map ? fmt::format("lost with a map of {} keyframes or fewer", options_.search.small_map_keyframes)
                                : fmt::format("no relocalization in {:.2f} s of usable frames", lost_s));
      } else {
        out.state = state_;
        out.map_id = map_->id();
        out.note = reloc.note.empty() ? "lost" : reloc.note;
        return out;
      }
    }
  }
  if (state_ == io::TrackingState::NotInitialized && !return_to_lost_map(frame, out)) {
    initialize(frame, out);
    if (state_ == io::TrackingState::Ok) lost_map_.reset();  // the new map holds
    out.map_id = map_->id();
    return out;
  }
  const bool relocalized_now = last_reloc_frame_ && *last_reloc_frame_ == frame.index;

  bool ok = relocalized_now;
  if (!ok) {
    LastFrameView view;
    {
      const map::MapLock lock(*map_);
      update_last_frame(lock);
      frame.reference_keyframe = reference_kf_;
      view = last_frame_view(lock);
    }
    if (velocity_) ok = track_with_motion_model(view, frame, *velocity_);
    if (!ok) {
      ReferenceView reference;
      {
        const map::MapLock lock(*map_);
        reference = reference_view(lock);
      }
      ok = track_reference_keyframe(reference, frame);  // no lock: on the copy
    }
    // Right after a relocalization there is no velocity, and the reference keyframe may be far
    // from the view: the last pose itself is the prediction (a camera that stopped).
    if (!ok && !velocity_ && last_frame_.T_c_w && last_frame_.index + 1 == frame.index) {
      ok = track_with_motion_model(view, frame, SE3());
    }
  }
  int inliers = 0;
  double match_share = 0;
  if (ok) ok = track_local_map(frame, inliers, match_share);
  // The relocalized frame and the next relocalize_confirm_frames must each match the local map as tracking
  // did: evidence for the place accumulates over views (a false place matched 27% once against
  // tracking's 53%, then 20-25%).
  const bool confirming = options_.relocalize_min_match_share > 0 && last_reloc_frame_ &&
                          frame.index <= *last_reloc_frame_ + confirm_frames();
  if (confirming) {
    std::string why = ok ? unconfirmed_relocalization(match_share)
                         : fmt::format("lost {} frame(s) after relocalizing: {} inliers", frame.index - *last_reloc_frame_,
                                       inliers);
    if (!why.empty()) {
      abandon_relocalization(frame, why, out);
      return out;
    }
  }
  if (ok && !confirming) remember_match_share(match_share);
  if (!confirming || frame.index == *last_reloc_frame_ + confirm_frames()) returned_from_.reset();
  out.map_id = map_->id();
  out.inliers = inliers;
  if (!ok) {
    state_ = io::TrackingState::Lost;
    lost_frames_ = 0;
    velocity_.reset();
    out.state = state_;
    out.note = fmt::format("lost: {} inliers (need {})", inliers, options_.min_inliers_tracking);
    return out;
  }
  if (last_frame_.T_c_w && last_frame_.index + 1 == frame.index) {
    velocity_ = *frame.T_c_w * last_frame_.T_c_w->inverse();
  } else {
    velocity_.reset();  // after relocalization or dropped frames: no reliable velocity
  }
  if (!localize_only_ && !confirming && need_new_keyframe(frame, inliers)) {
    create_keyframe(frame);
    out.new_keyframe = true;
  }
  // Outliers do not travel to the next frame's motion-model search.
  for (size_t i = 0; i < frame.size(); ++i)
    if (frame.outlier[i]) frame.points[i].reset(), frame.outlier[i] = false;
  out.state = state_;
  out.T_c_w = frame.T_c_w;
  remember_reference(frame, out);
  // Speeds and the last pose only from frames whose place is confirmed.
  if (!confirming) observe_motion(frame);
  last_frame_ = std::move(frame);
  return out;
}

void Tracking::observe_motion(const Frame& frame) {
  if (!frame.reference_keyframe || !frame.T_c_w) return;
  const map::MapLock lock(*map_);  // the keyframe's pose is local mapping's too
  motion_bound_.observe(map_->id(), frame.reference_keyframe, *frame.T_c_w, frame.t_ns);
}

void Tracking::update_last_frame(const map::MapGuard& lock) {
  map::expect_held(lock, *map_);
  if (last_frame_.T_c_w && last_frame_.reference_keyframe) {
    last_frame_.T_c_w = pose_from_reference(lock, *map_, *last_frame_.reference_keyframe, last_T_c_r_);
  }
  for (auto& p : last_frame_.points) {
    while (p && p->bad() && p->replaced_by()) p = p->replaced_by();
  }
}

void Tracking::remember_reference(Frame& frame, TrackOutcome& out) {
  const map::MapLock lock(*map_);
  if (reference_kf_) frame.reference_keyframe = reference_kf_;
  if (!frame.reference_keyframe || !frame.T_c_w) return;
  last_T_c_r_ = *frame.T_c_w * frame.reference_keyframe->T_c_w().inverse();
  out.reference_keyframe = frame.reference_keyframe;
  out.T_c_r = last_T_c_r_;
  std::vector<size_t> inliers;
  for (size_t i = 0; i < frame.size(); ++i) {
    const auto& p = frame.points[i];
    if (p && !p->bad() && !frame.outlier[i]) out.inlier_keypoints.push_back(static_cast<uint32_t>(i));
    if (p && !p->bad() && !frame.outlier[i] && p->id() <= UINT32_MAX) inliers.push_back(i);
  }
  if (!options_.refine_frame_poses) return;
  // Evenly spread over the keypoints (which the extractor orders by level and cell).
  const size_t n = std::min(inliers.size(), static_cast<size_t>(options_.refine_max_observations));
  out.matches.reserve(n);
  const auto& f = *frame.features;
  for (size_t k = 0; k < n; ++k) {
    const size_t i = inliers[k * inliers.size() / n];
    const Vec2& px = f.undistorted_px[i];
    out.matches.push_back({static_cast<uint32_t>(frame.points[i]->id()), static_cast<float>(px.x()),
                           static_cast<float>(px.y()), static_cast<uint8_t>(f.level(static_cast<int>(i)))});
  }
}

bool Tracking::initialize(Frame& frame, TrackOutcome& out) {
  InitializationResult init = initializer_.process(frame);
  out.state = init.rotation_only ? io::TrackingState::RotationOnly : io::TrackingState::NotInitialized;
  out.note = init.status;
  if (init.rotation_only) out.rotation_reference_frame = init.reference_index, out.R_c_ref = init.R_c_ref;
  if (!init.ok) return false;
  std::string why;
  if (!create_initial_map(frame, init, why, out.map_origin)) {
    out.note = init.status + "; rejected: " + why;
    return false;
  }
  out.state = io::TrackingState::Ok;
  out.T_c_w = frame.T_c_w;
  out.new_keyframe = true;
  if (!first_init_frame_) first_init_frame_ = frame.index;
  remember_reference(frame, out);
  observe_motion(frame);
  last_frame_ = std::move(frame);
  return true;
}

bool Tracking::create_initial_map(Frame& frame, const InitializationResult& init, std::string& why,
                                  map::KeyFramePtr& origin) {
  const Frame& ref = init.reference;
  auto kf0 = std::make_shared<map::KeyFrame>(map_->next_keyframe_id(), ref.index, ref.t_ns, ref.features, SE3());
  auto kf1 = std::make_shared<map::KeyFrame>(map_->next_keyframe_id(), frame.index, frame.t_ns, frame.features,
                                             init.two_view.T_c2_c1);
  kf0->make_root();
  Frame ref_copy = ref;
  set_keyframe_bow(*kf0, ref_copy);
  set_keyframe_bow(*kf1, frame);
  std::vector<map::MapPointPtr> points;
  {
    const map::MapLock lock(*map_);
    for (size_t k = 0; k < init.pairs.size(); ++k) {
      if (!init.two_view.triangulated[k]) continue;
      const auto [i1, i2] = init.pairs[k];
      auto p = std::make_shared<map::MapPoint>(map_->next_point_id(), init.two_view.points_c1[k], kf1->id());
      p->add_observation(kf0.get(), static_cast<size_t>(i1));
      p->add_observation(kf1.get(), static_cast<size_t>(i2));
      kf0->set_point(static_cast<size_t>(i1), p);
      kf1->set_point(static_cast<size_t>(i2), p);
      p->update_descriptor();
      p->update_normal_and_depth();
      points.push_back(p);
    }
    kf0->update_connections(options_.min_covisibility_weight);
    kf1->update_connections(options_.min_covisibility_weight);
  }
  // Full BA of the two views (kf0 fixed), then scale so the median depth is 1.
  std::vector<optimize::BAKeyframe> kfs = {{kf0->T_c_w(), true}, {kf1->T_c_w(), false}};
  std::vector<optimize::BAPoint> pts;
  std::vector<optimize::BAObservation> obs;
  for (size_t j = 0; j < points.size(); ++j) {
    pts.push_back({points[j]->position()});
    size_t k = 0;
    for (const map::KeyFramePtr& kf : {kf0, kf1}) {
      const size_t idx = points[j]->index_in(kf.get());
      const auto& f = kf->features();
      obs.push_back({k++, j, f.undistorted_px[idx], f.levels.inv_sigma2[static_cast<size_t>(f.level(static_cast<int>(idx)))]});
    }
  }
  optimize::BAOptions bo;
  bo.iterations_first = options_.init_ba_iterations;
  bo.second_pass = false;
  bo.solver = options_.ba_solver;
  const auto ba = optimize::bundle_adjust(kfs, pts, obs, intrinsics(camera_), bo);
  spdlog::debug("initial BA: {} points, rms {:.2f} -> {:.2f} (whitened px), {} outlier observations", points.size(),
                ba.initial_rms_px, ba.final_rms_px, ba.n_outliers);
  kf1->set_pose(kfs[1].T_c_w);
  for (size_t j = 0; j < points.size(); ++j) points[j]->set_position(pts[j].p_w);
  const double median_depth = kf0->median_depth();
  const int tracked = kf1->n_tracked_points(1);
  // As many points as the pair needed matches (Initializer::points_needed), at most DarkSLAM.init.minMapPoints.
  const int min_points = std::min(options_.init_min_map_points, std::max(init.min_points, 1));
  if (median_depth <= 0 || tracked < min_points) {
    why = fmt::format("after bundle adjustment median depth {:.3f}, {} points (need {})", median_depth, tracked,
                      min_points);
    return false;
  }
  const double s = 1.0 / median_depth;
  kf1->set_pose(SE3(kf1->T_c_w().quat(), kf1->T_c_w().translation() * s));
  {
    const map::MapLock lock(*map_);
    for (auto& p : points) {
      p->set_position(p->position() * s);
      p->update_normal_and_depth();
      map_->add_point(p);
    }
  }
  insert_keyframes({kf0, kf1});
  origin = kf0;

  frame.T_c_w = kf1->T_c_w();
  frame.clear_matches();
  for (size_t i = 0; i < kf1->size(); ++i) frame.points[i] = kf1->point(i);
  frame.reference_keyframe = kf1;
  reference_kf_ = kf1;
  last_kf_ = kf1;
  last_kf_frame_ = frame.index;
  {
    const map::MapLock lock(*map_);
    local_kfs_ = {kf0, kf1};
    local_points_ = points;
  }
  state_ = io::TrackingState::Ok;
  velocity_.reset();
  return true;
}

std::vector<optimize::PoseObservation> Tracking::observations_at(const Frame& frame, const std::vector<const Vec3*>& p_w,
                                                                std::vector<size_t>& index) const {
  std::vector<optimize::PoseObservation> obs;
  index.clear();
  const auto& f = *frame.features;
  for (size_t i = 0; i < frame.size(); ++i) {
    if (!p_w[i]) continue;
    obs.push_back({*p_w[i], f.undistorted_px[i], f.levels.inv_sigma2[static_cast<size_t>(f.level(static_cast<int>(i)))]});
    index.push_back(i);
  }
  return obs;
}

int Tracking::solve_pose(Frame& frame, const std::vector<optimize::PoseObservation>& obs,
                         const std::vector<size_t>& index) const {
  SE3 T = *frame.T_c_w;
  const auto r = optimize::optimize_pose(T, obs, intrinsics(camera_));
  frame.T_c_w = T;
  for (size_t k = 0; k < index.size(); ++k) frame.outlier[index[k]] = r.outlier[k];
  return r.n_inliers;
}

Tracking::LastFrameView Tracking::last_frame_view(const map::MapGuard& lock) const {
  map::expect_held(lock, *map_);
  LastFrameView v;
  if (!last_frame_.features) return v;
  const auto& lf = *last_frame_.features;
  for (size_t i = 0; i < last_frame_.size(); ++i) {
    const auto& p = last_frame_.points[i];
    if (!p || p->bad() || last_frame_.outlier[i]) continue;
    v.points.push_back(p);
    v.p_w.push_back(p->position());
    v.descriptors.push_back(p->descriptor());
    v.levels.push_back(lf.level(static_cast<int>(i)));
    v.angles_deg.push_back(lf.angle(static_cast<int>(i)));
  }
  return v;
}

int Tracking::search_from(const LastFrameView& view, Frame& frame, const SE3& T_c_w,
                          const feature::ProjectionSearchOptions& so, bool widen) {
  frame.T_c_w = T_c_w;
  frame.clear_matches();
  std::vector<feature::ProjectionQuery> queries;
  std::vector<size_t> from;  // view index of each query
  for (size_t k = 0; k < view.points.size(); ++k) {
    const Vec3 p_c = T_c_w * view.p_w[k];
    if (p_c.z() <= 0) continue;
    feature::ProjectionQuery q;
    q.px = camera_.project_undistorted(p_c);
    q.level = view.levels[k];
    q.descriptor = view.descriptors[k].data();
    q.angle_deg = view.angles_deg[k];
    queries.push_back(q);
    from.push_back(k);
  }
  std::vector<const Vec3*> p_w(frame.size(), nullptr);  // per keypoint: its match's position
  auto assign = [&](const std::vector<int>& m) {
    int n = 0;
    std::fill(p_w.begin(), p_w.end(), nullptr);
    for (size_t k = 0; k < m.size(); ++k) {
      if (m[k] < 0) continue;
      const auto i = static_cast<size_t>(m[k]);
      frame.points[i] = view.points[from[k]];
      p_w[i] = &view.p_w[from[k]];
      ++n;
    }
    return n;
  };
  int n = assign(feature::search_by_projection(queries, *frame.features, so));
  const int min_matches = options_.search.motion_min_matches;
  if (n < min_matches && widen) {
    frame.clear_matches();
    feature::ProjectionSearchOptions wider = so;
    wider.radius = 2 * so.radius;
    n = assign(feature::search_by_projection(queries, *frame.features, wider));
  }
  if (n < min_matches) {
    spdlog::debug("frame {}: motion model found {} matches of {} projected points", frame.index, n, queries.size());
    return 0;
  }
  // The pose from the view's positions: no lock while it is solved.
  std::vector<size_t> index;
  const auto obs = observations_at(frame, p_w, index);
  const int inliers = solve_pose(frame, obs, index);
  for (size_t i = 0; i < frame.size(); ++i)
    if (frame.outlier[i]) frame.points[i].reset(), frame.outlier[i] = false;
  spdlog::debug("frame {}: motion model {} matches, {} inliers", frame.index, n, inliers);
  return inliers;
}

bool Tracking::track_with_motion_model(const LastFrameView& view, Frame& frame, const SE3& velocity) {
  const SE3 predicted = velocity * *last_frame_.T_c_w;
  feature::ProjectionSearchOptions so;
  so.radius = options_.search.motion_radius_px;  // ORB-SLAM2's monocular 15 px (30 when it finds too few)
  so.levels_below = 1;
  so.levels_above = 1;
  so.nn_ratio = options_.search.motion_nn_ratio;
  so.check_orientation = true;
  SE3 start = predicted;
  bool corrected = false;
  if (options_.motion_wide_radius_px > 0) {
    // A turn that starts or stops moves the view by more than half the period of a repeated
    // texture (planks, shelves, tiles) from where constant velocity puts it, and the narrow
    // window then locks onto the neighbouring copies, consistently enough to pass. A wide
    // window that keeps only unambiguous matches (no look-alike elsewhere in it) first
    // corrects the prediction (opt-in: docs/benchmarks.md, "Repeated texture").
    feature::ProjectionSearchOptions wide = so;
    wide.radius = options_.motion_wide_radius_px;
    wide.nn_ratio = options_.search.wide_nn_ratio;
    wide.distinct_sigmas = options_.search.wide_distinct_sigmas;
    const int wide_inliers = search_from(view, frame, predicted, wide, false);
    spdlog::debug("frame {}: {} inliers from unambiguous wide matches", frame.index, wide_inliers);
    if (wide_inliers >= options_.min_inliers_tracking) start = *frame.T_c_w, corrected = true;
  }
  int inliers = search_from(view, frame, start, so, true);
  // A wrong correction must not lose a frame that constant velocity would have tracked.
  if (inliers < options_.min_inliers_motion && corrected) inliers = search_from(view, frame, predicted, so, true);
  return inliers >= options_.min_inliers_motion;
}

Tracking::ReferenceView Tracking::reference_view(const map::MapGuard& lock) const {
  map::expect_held(lock, *map_);
  ReferenceView v;
  if (!reference_kf_ || reference_kf_->bad()) return v;
  const auto& kf = *reference_kf_;
  v.id = kf.id();
  v.features = kf.features_ptr();
  v.bow_groups = kf.bow_groups_ptr();
  v.has_bow = kf.has_bow();
  v.points.resize(kf.size());
  v.p_w.resize(kf.size());
  v.usable.assign(kf.size(), 0);
  for (size_t i = 0; i < kf.size(); ++i) {
    const auto& p = kf.point(i);
    if (!p || p->bad()) continue;
    v.points[i] = p;
    v.p_w[i] = p->position();
    v.usable[i] = 1;
  }
  return v;
}

bool Tracking::track_reference_keyframe(const ReferenceView& kf, Frame& frame) {
  if (!kf.features) return false;
  frame.clear_matches();
  // With a vocabulary, candidates share a vocabulary node (ORB-SLAM2's SearchByBoW); without one
  // every usable feature is in one group.
  feature::GroupMatchOptions go;
  go.nn_ratio = options_.search.reference_nn_ratio;
  std::vector<feature::Match> matches;
  if (kf.has_bow && ensure_bow(frame)) {
    matches = feature::match_by_groups(*kf.features, *kf.bow_groups, *frame.features, frame.bow->groups, go, &kf.usable,
                                       nullptr);
  } else {
    feature::FeatureGroups g1, g2;
    for (size_t i = 0; i < kf.usable.size(); ++i)
      if (kf.usable[i]) g1[0].push_back(static_cast<int>(i));
    for (size_t i = 0; i < frame.size(); ++i) g2[0].push_back(static_cast<int>(i));
    matches = feature::match_by_groups(*kf.features, g1, *frame.features, g2, go, &kf.usable, nullptr);
  }
  spdlog::debug("frame {}: reference keyframe {} gives {} matches", frame.index, kf.id, matches.size());
  if (static_cast<int>(matches.size()) < options_.search.reference_min_matches) return false;
  std::vector<const Vec3*> p_w(frame.size(), nullptr);
  for (const auto& m : matches) {
    frame.points[static_cast<size_t>(m.i2)] = kf.points[static_cast<size_t>(m.i1)];
    p_w[static_cast<size_t>(m.i2)] = &kf.p_w[static_cast<size_t>(m.i1)];
  }
  frame.T_c_w = *last_frame_.T_c_w;
  std::vector<size_t> index;
  const int inliers = solve_pose(frame, observations_at(frame, p_w, index), index);
  for (size_t i = 0; i < frame.size(); ++i)
    if (frame.outlier[i]) frame.points[i].reset(), frame.outlier[i] = false;
  return inliers >= options_.min_inliers_motion;
}

void Tracking::update_local_map(const map::MapGuard& lock, const Frame& frame) {
  map::expect_held(lock, *map_);
  // Local keyframes: those that see the frame's points, plus their best neighbours, children
  // and parents (ORB-SLAM2's UpdateLocalKeyFrames), at most DarkSLAM.tracking.localKeyframes.
  map::KeyFrameMap<int> counter;
  for (size_t i = 0; i < frame.size(); ++i) {
    const auto& p = frame.points[i];
    if (!p || p->bad()) continue;
    for (const auto& [kf, idx] : p->observations()) ++counter[kf];
  }
  if (counter.empty()) return;
  map::KeyFrameSet chosen;
  std::vector<map::KeyFrame*> order;
  map::KeyFrame* best = nullptr;
  int best_n = 0;
  for (const auto& [kf, n] : counter) {
    if (kf->bad()) continue;
    if (n > best_n) best = kf, best_n = n;
    if (chosen.insert(kf).second) order.push_back(kf);
  }
  const size_t first_ring = order.size();
  const size_t max_kfs = static_cast<size_t>(options_.search.local_max_keyframes);
  for (size_t k = 0; k < first_ring && order.size() < max_kfs; ++k) {
    for (map::KeyFrame* n : order[k]->best_covisibles(static_cast<size_t>(options_.search.local_covisibles)))
      if (!n->bad() && chosen.insert(n).second) order.push_back(n);
    for (map::KeyFrame* c : order[k]->children())
      if (!c->bad() && chosen.insert(c).second) order.push_back(c);
    if (map::KeyFrame* p = order[k]->parent(); p && !p->bad() && chosen.insert(p).second) order.push_back(p);
  }
  local_kfs_.clear();
  for (map::KeyFrame* kf : order) {
    if (auto ptr = map_->keyframe(kf->id())) local_kfs_.push_back(ptr);
  }
  if (best) {
    if (auto ptr = map_->keyframe(best->id())) reference_kf_ = ptr;
  }
  local_points_.clear();
  std::unordered_set<const map::MapPoint*> seen;  // membership only: the order is the keyframes'
  size_t capacity = 0;
  for (const auto& kf : local_kfs_) capacity += kf->points().size();
  seen.reserve(capacity);
  for (const auto& kf : local_kfs_) {
    for (const auto& p : kf->points())
      if (p && !p->bad() && seen.insert(p.get()).second) local_points_.push_back(p);
  }
}

Tracking::LocalMapView Tracking::local_map_view(const map::MapGuard& lock, const Frame& frame) const {
  map::expect_held(lock, *map_);
  LocalMapView v;
  v.p_w.assign(frame.size(), std::nullopt);
  std::unordered_set<const map::MapPoint*> matched(2 * frame.size());
  for (size_t i = 0; i < frame.size(); ++i) {
    const auto& p = frame.points[i];
    if (!p) continue;
    matched.insert(p.get());
    v.visible.push_back(p.get());
    if (!p->bad()) v.p_w[i] = p->position();
  }
  v.visible.reserve(matched.size() + local_points_.size());
  v.predictions.reserve(local_points_.size());
  v.query_points.reserve(local_points_.size());
  v.query_p_w.reserve(local_points_.size());
  v.descriptors.reserve(local_points_.size());
  for (size_t k = 0; k < local_points_.size(); ++k) {
    map::MapPoint& p = *local_points_[k];
    if (p.bad() || matched.count(&p)) continue;
    const auto pred = predict_in_view(p, *frame.T_c_w, *frame.features, camera_, options_.search.local_min_view_cos);
    if (!pred) continue;
    v.visible.push_back(&p);
    v.predictions.push_back(*pred);
    v.query_points.push_back(k);
    v.query_p_w.push_back(p.position());
    v.descriptors.push_back(p.descriptor());
  }
  v.in_view = static_cast<int>(matched.size() + v.predictions.size());
  return v;
}

int Tracking::search_local_points(LocalMapView& view, Frame& frame) const {
  std::vector<uint8_t> taken(frame.size(), 0);
  for (size_t i = 0; i < frame.size(); ++i) taken[i] = frame.points[i] != nullptr;
  std::vector<feature::ProjectionQuery> queries;
  for (size_t k = 0; k < view.predictions.size(); ++k) queries.push_back(projection_query(view.descriptors[k], view.predictions[k]));
  feature::ProjectionSearchOptions so;
  // A wider window right after relocalization, whose pose is less certain.
  so.radius = last_reloc_frame_ && frame.index < *last_reloc_frame_ + 2 ? options_.search.local_radius_after_reloc_px
                                                                        : options_.search.local_radius_px;
  so.levels_below = 1;
  so.levels_above = 0;
  so.nn_ratio = options_.search.local_nn_ratio;
  const auto m = feature::search_by_projection(queries, *frame.features, so, taken);
  int n = 0;
  for (size_t k = 0; k < m.size(); ++k) {
    if (m[k] < 0) continue;
    const auto i = static_cast<size_t>(m[k]);
    frame.points[i] = local_points_[view.query_points[k]];
    view.p_w[i] = view.query_p_w[k];
    ++n;
  }
  return n;
}

bool Tracking::track_local_map(Frame& frame, int& inliers, double& match_share) {
  LocalMapView view;
  {
    const map::MapLock lock(*map_);
    update_local_map(lock, frame);
    view = local_map_view(lock, frame);
  }
  // The search and the pose on the copy, without the lock.
  const int found = search_local_points(view, frame);
  std::vector<const Vec3*> p_w(frame.size(), nullptr);
  for (size_t i = 0; i < frame.size(); ++i)
    if (view.p_w[i]) p_w[i] = &*view.p_w[i];
  std::vector<size_t> index;
  inliers = solve_pose(frame, observations_at(frame, p_w, index), index);
  spdlog::debug("frame {}: local map {} kfs {} points ({} in view), {} new matches, {} inliers", frame.index,
                local_kfs_.size(), local_points_.size(), view.in_view, found, inliers);
  // The counters for culling, in one short batch.
  const map::MapLock lock(*map_);
  for (map::MapPoint* p : view.visible) p->increase_visible();
  inliers = 0;
  for (size_t i = 0; i < frame.size(); ++i) {
    const auto& p = frame.points[i];
    if (!p) continue;
    if (!frame.outlier[i]) {
      p->increase_found();
      if (p->n_observations() > 0) ++inliers;
    }
  }
  match_share = view.in_view > 0 ? static_cast<double>(inliers) / view.in_view : 0.0;
  const bool after_reloc = last_reloc_frame_ && frame.index < *last_reloc_frame_ + static_cast<size_t>(options_.frame_rate_hz);
  return inliers >= (after_reloc ? options_.search.min_inliers_after_reloc : options_.min_inliers_tracking);
}

bool Tracking::need_new_keyframe(const Frame& frame, int inliers) const {
  const map::MapLock lock(*map_);
  const size_t n_kfs = map_->n_keyframes();
  const size_t max_frames_reloc = static_cast<size_t>(options_.frame_rate_hz);
  if (last_reloc_frame_ && frame.index < *last_reloc_frame_ + max_frames_reloc && n_kfs > max_frames_reloc) return false;
  const int min_obs = n_kfs <= 2 ? 2 : 3;
  const int ref_matches = reference_kf_ ? reference_kf_->n_tracked_points(min_obs) : 0;
  const size_t max_frames = static_cast<size_t>(options_.frame_rate_hz);
  const bool idle = mapping_.accepts_keyframes();
  const bool c1a = frame.index >= last_kf_frame_ + max_frames;
  const bool c1b = idle;  // min frames 0
  const bool c2 = inliers < options_.keyframe_ref_ratio * ref_matches && inliers > options_.keyframe_min_inliers;
  if ((c1a || c1b) && c2) {
    if (idle) return true;
    mapping_.interrupt_ba();
  }
  return false;
}

void Tracking::create_keyframe(Frame& frame) {
  map::KeyFramePtr kf;
  {
    const map::MapLock lock(*map_);
    kf = std::make_shared<map::KeyFrame>(map_->next_keyframe_id(), frame.index, frame.t_ns, frame.features, *frame.T_c_w);
    for (size_t i = 0; i < frame.size(); ++i)
      if (frame.points[i] && !frame.outlier[i] && !frame.points[i]->bad()) kf->set_point(i, frame.points[i]);
  }
  set_keyframe_bow(*kf, frame);
  reference_kf_ = kf;
  frame.reference_keyframe = kf;
  last_kf_ = kf;
  last_kf_frame_ = frame.index;
  insert_keyframes({kf});
}

void Tracking::insert_keyframes(std::initializer_list<map::KeyFramePtr> kfs) {
  for (const map::KeyFramePtr& kf : kfs) mapping_.insert_keyframe({map_, kf});
}

bool Tracking::ensure_bow(Frame& frame) const {
  if (!vocabulary_) return false;
  if (!frame.bow) frame.bow = std::make_shared<const BowData>(compute_bow(*vocabulary_, frame.features->descriptors));
  return true;
}

void Tracking::set_keyframe_bow(map::KeyFrame& kf, Frame& frame) const {
  if (!ensure_bow(frame)) return;
  kf.set_bow(frame.bow->bow, frame.bow->groups);
}

}  // namespace darkslam::slam
