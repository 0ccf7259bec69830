#include "slam/system.h"

#include <algorithm>
#include <map>
#include <set>

#include "common/error.h"
#include "common/timer.h"
#include <spdlog/spdlog.h>
#include "optimize/pose_optimizer.h"
#include "slam/global_ba.h"
#include "slam/place_recognition.h"
#include "slam/reference_pose.h"

namespace darkslam::slam {

namespace {
std::shared_ptr<const place::Vocabulary> load_vocabulary(const SlamOptions& o) {
  if (o.vocabulary == "none") return nullptr;
  std::filesystem::path path = o.vocabulary.empty() ? default_vocabulary_path() : std::filesystem::path(o.vocabulary);
  if (path.empty()) {
    spdlog::warn("no bag-of-words vocabulary found (set DarkSLAM.vocabulary or DARKSLAM_VOCAB): relocalization "
                 "matches by brute force and loops are not closed");
    return nullptr;
  }
  Stopwatch clock;
  auto v = std::make_shared<const place::Vocabulary>(place::Vocabulary::load(path));
  spdlog::info("vocabulary {} ({} words, k {}, L {}) loaded in {:.0f} ms", path.string(), v->n_words(), v->k(),
               v->depth(), clock.elapsed_ms());
  return v;
}

feature::OrbExtractorOptions init_options(const SlamOptions& o) {
  feature::OrbExtractorOptions e = o.extractor;
  e.n_features *= o.init_features_factor;
  return e;
}
}  // namespace

System::System(const geometry::PinholeCamera& camera, const SlamOptions& options)
    : camera_(camera),
      options_(options),
      vocabulary_(load_vocabulary(options_)),
      extractor_(options_.extractor),
      init_extractor_(init_options(options_)) {
  mapping_ = std::make_unique<LocalMapping>(options_, camera_);
  if (options_.loop_closing && vocabulary_) {
    loop_closing_ = std::make_unique<LoopClosing>(options_, camera_, *mapping_, vocabulary_);
    mapping_->set_keyframe_sink([lc = loop_closing_.get()](const KeyframeMessage& m) { lc->insert_keyframe(m); });
    loop_closing_->start();
  } else if (options_.loop_closing) {
    spdlog::info("loop closing is off: it needs a vocabulary");
  }
  tracking_ = std::make_unique<Tracking>(options_, camera_, *mapping_, vocabulary_);
  mapping_->start();
}

System::~System() { finish(); }

ExtractedFrame System::extract(const cv::Mat& gray, size_t index, bool for_initialization) {
  if (gray.type() != CV_8UC1) fail("SLAM input must be 8-bit gray (frame {})", index);
  if (gray.cols != camera_.width() || gray.rows != camera_.height()) {
    fail("frame {} is {}x{}, the camera is {}x{}", index, gray.cols, gray.rows, camera_.width(), camera_.height());
  }
  Stopwatch clock;
  feature::OrbExtractor& ex = for_initialization ? init_extractor_ : extractor_;
  std::vector<cv::KeyPoint> keypoints;
  cv::Mat descriptors;
  ex.extract(gray, keypoints, descriptors);
  ExtractedFrame e;
  e.features = std::make_shared<const feature::FrameFeatures>(
      feature::FrameFeatures::build(std::move(keypoints), std::move(descriptors), ex.levels(), camera_));
  e.for_initialization = for_initialization;
  e.extract_ms = clock.elapsed_ms();
  return e;
}

std::optional<std::string> System::worker_failure() const {
  if (auto f = mapping_->failure()) return f;
  if (loop_closing_) return loop_closing_->failure();
  return std::nullopt;
}

FrameResult System::process(const cv::Mat& gray, int64_t t_ns, size_t index, ExtractedFrame extracted) {
  if (auto f = worker_failure()) throw WorkerFailed(fmt::format("frame {}: {}", index, *f));
  FrameResult r;
  if (!extracted.features || extracted.for_initialization != initializing()) {
    extracted = extract(gray, index, initializing());
  }
  r.n_keypoints = extracted.features->size();
  r.extract_ms = extracted.extract_ms;
  Stopwatch clock;
  auto features = std::move(extracted.features);
  r.outcome = tracking_->track(Frame(index, t_ns, std::move(features)));
  if (r.outcome.state == io::TrackingState::RotationOnly && r.outcome.rotation_reference_frame) {
    // References only move forward: frames about an earlier one can no longer be placed.
    if (!rotation_only_.empty() && rotation_only_.back().reference_frame != *r.outcome.rotation_reference_frame)
      rotation_only_.clear();
    rotation_only_.push_back({t_ns, *r.outcome.rotation_reference_frame, r.outcome.R_c_ref});
  }
  if (r.outcome.map_origin) place_frames_before_initialization(*r.outcome.map_origin);
  if (r.outcome.state == io::TrackingState::Ok && r.outcome.T_c_w) {
    r.T_w_c = r.outcome.T_c_w->inverse();
    tracked_.push_back({t_ns,
                        r.outcome.reference_keyframe ? std::optional(r.outcome.reference_keyframe->id()) : std::nullopt,
                        r.outcome.T_c_r, tracking_->map(), match_log_.append(r.outcome.matches)});
  }
  r.track_ms = clock.elapsed_ms();
  return r;
}

void System::place_frames_before_initialization(const map::KeyFrame& origin) {
  // The reference frame is the map's origin; a pure rotation about its centre is [R_c_ref | 0].
  tracked_.push_back({origin.t_ns(), origin.id(), SE3(), tracking_->map(), {}, true});
  for (const RotationOnlyFrame& f : rotation_only_) {
    if (f.reference_frame != origin.frame_index()) continue;
    tracked_.push_back({f.t_ns, origin.id(), SE3(Quat(f.R_c_ref).normalized(), Vec3::Zero()), tracking_->map(), {}, true});
  }
  rotation_only_.clear();
}

size_t System::frames_placed_before_initialization() const {
  size_t n = 0;
  int map_id = -1;
  for (const auto& f : tracked_) n += f.placed && counts(f, map_id);
  return n;
}

void System::finish() {
  if (finished_) return;
  finished_ = true;
  mapping_->wait_idle();
  if (loop_closing_) {
    loop_closing_->wait_idle();  // a correction pauses and resumes mapping: it must still run
    mapping_->wait_idle();
  }
  mapping_->stop();
  if (loop_closing_) loop_closing_->stop();
  if (const auto f = worker_failure()) {
    spdlog::error("{}; no final bundle adjustment", *f);
    return;
  }
  if (options_.final_ba_iterations > 0 && !tracking_->localize_only()) final_bundle_adjustment();
}

void System::final_bundle_adjustment() {
  const std::vector<int> ids = maps_with_frames();
  const optimize::PinholeIntrinsics intrinsics{camera_.fx(), camera_.fy(), camera_.cx(), camera_.cy()};
  for (const auto& m : tracking_->maps()) {
    if (std::find(ids.begin(), ids.end(), m->id()) == ids.end()) continue;
    Stopwatch clock;
    const map::MapLock lock(*m);  // the threads are stopped: nothing else holds it
    GlobalBaProblem problem = global_ba_snapshot(lock, *m);
    if (problem.keyframes.size() < 3) continue;
    spdlog::info("final global bundle adjustment of map {}: {} keyframes, {} points, up to {} iterations", m->id(),
                 problem.keyframes.size(), problem.points.size(), options_.final_ba_iterations);
    global_ba_solve(problem, intrinsics, options_.final_ba_iterations, nullptr, options_.ba_solver);
    global_ba_merge(lock, *m, problem);
    ++final_ba_.maps;
    final_ba_.keyframes += problem.keyframes.size();
    final_ba_.points += problem.points.size();
    final_ba_.ms += clock.elapsed_ms();
    spdlog::info("final global bundle adjustment of map {} done in {:.0f} ms", m->id(), clock.elapsed_ms());
  }
}

System::MapNow System::map_now(const std::shared_ptr<const map::Map>& tracked_in) {
  MapNow now{tracked_in, 1.0};
  while (auto next = now.map->merged_into()) {
    now.scale *= now.map->merged_scale();
    now.map = next;
  }
  return now;
}

bool System::counts(const TrackedFrame& f, int& map_id) const {
  if (!f.reference || tracking_->discarded(f.map->id())) return false;
  map_id = map_now(f.map).map->id();
  return !tracking_->discarded(map_id);
}

int System::trajectory_map() const {
  std::map<int, size_t> frames;
  int id = -1;
  for (const auto& f : tracked_) {
    if (counts(f, id)) ++frames[id];
  }
  int best = -1;
  size_t best_n = 0;
  for (const auto& [map_id, n] : frames) {
    if (n >= best_n) best = map_id, best_n = n;
  }
  return best;
}

std::vector<int> System::maps_with_frames() const {
  std::set<int> ids;
  int id = -1;
  for (const auto& f : tracked_) {
    if (counts(f, id)) ids.insert(id);
  }
  return {ids.begin(), ids.end()};
}

io::Trajectory System::frame_trajectory(std::optional<int> map_id, bool refine) const {
  if (!finished_) fail("System::frame_trajectory() needs finish() first");
  const int id = map_id.value_or(trajectory_map());
  io::Trajectory t;
  t.reserve(tracked_.size());
  int frame_map = -1;
  for (const auto& f : tracked_) {
    if (!counts(f, frame_map) || frame_map != id) continue;
    if (const auto T_c_w = final_pose(f, refine)) t.push_back({f.t_ns, T_c_w->inverse()});
  }
  return t;
}

std::optional<SE3> System::final_pose(const TrackedFrame& f, bool refine) const {
  // As many matches as tracking needs (DarkSLAM.tracking.minInliers).
  const size_t kMinMatches = static_cast<size_t>(options_.min_inliers_tracking);
  std::vector<optimize::PoseObservation> obs;
  SE3 T_c_w;
  const MapNow now = map_now(f.map);
  {
    const map::MapLock lock(*now.map);
    const auto T = now.map->pose_from(lock, *f.reference, SE3(f.T_c_r.quat(), f.T_c_r.translation() * now.scale));
    if (!T) return std::nullopt;
    T_c_w = *T;
    if (!refine || f.matches.count < kMinMatches) return T_c_w;
    const auto& inv_sigma2 = extractor_.levels().inv_sigma2;
    const std::vector<FrameMatch> matches = match_log_.read(f.matches);
    obs.reserve(matches.size());
    for (const FrameMatch& m : matches) {
      const auto it = now.map->points().find(m.point_id);
      if (it == now.map->points().end()) continue;  // culled, or fused into another point
      const map::MapPoint& p = *it->second;
      if (p.bad() || m.level >= inv_sigma2.size()) continue;
      obs.push_back({p.position(), Vec2(m.u, m.v), inv_sigma2[m.level]});
    }
  }
  if (obs.size() < kMinMatches) return T_c_w;
  SE3 T = T_c_w;
  const auto r = optimize::optimize_pose(T, obs, {camera_.fx(), camera_.fy(), camera_.cx(), camera_.cy()});
  return r.n_inliers >= static_cast<int>(kMinMatches) ? T : T_c_w;
}

map::MapFileInfo System::load_map(const std::filesystem::path& file, bool localize_only) {
  map::MapLoadOptions lo;
  lo.map_id = 0;
  lo.vocabulary = vocabulary_.get();
  if (vocabulary_) {
    lo.compute_bow = [this](map::KeyFrame& kf) {
      BowData b = compute_bow(*vocabulary_, kf.features().descriptors);
      kf.set_bow(std::move(b.bow), std::move(b.groups));
    };
  }
  map::MapFileInfo info;
  auto m = map::load_map(file, camera_, lo, &info);
  tracking_->adopt_map(std::move(m));
  if (localize_only) {
    tracking_->set_localize_only(true);
    mapping_->stop();
  }
  return info;
}

size_t System::save_map(const std::filesystem::path& file) {
  mapping_->wait_idle();
  return map::save_map(file, *tracking_->map(), camera_, vocabulary_.get());
}

io::Trajectory System::keyframe_trajectory(std::optional<int> map_id) const {
  const int id = map_id.value_or(trajectory_map());
  io::Trajectory t;
  for (const auto& m : tracking_->maps()) {
    if (m->id() != id) continue;
    const map::MapLock lock(*m);
    for (const auto& [kf_id, kf] : m->keyframes()) {
      if (!kf->bad()) t.push_back({kf->t_ns(), kf->T_w_c()});
    }
  }
  std::sort(t.begin(), t.end(), [](const auto& a, const auto& b) { return a.t_ns < b.t_ns; });
  return t;
}

MapSummary System::current_map() const {
  const auto& m = tracking_->map();
  const map::MapLock lock(*m);
  return {m->id(), m->n_keyframes(), m->n_points()};
}

std::vector<MapPointView> System::map_points(std::optional<int> map_id) const {
  const int id = map_id.value_or(tracking_->map()->id());
  std::vector<MapPointView> points;
  for (const auto& m : tracking_->maps()) {
    if (m->id() != id) continue;
    const map::MapLock lock(*m);
    for (const auto& [point_id, p] : m->points()) {
      if (!p->bad()) points.push_back({point_id, p->position(), p->n_observations()});
    }
  }
  std::sort(points.begin(), points.end(), [](const auto& a, const auto& b) { return a.id < b.id; });
  return points;
}

}  // namespace darkslam::slam
