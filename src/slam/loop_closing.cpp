#include "slam/loop_closing.h"

#include <cassert>
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <numbers>
#include <optional>
#include <set>

#include "common/thread_priority.h"
#include "common/timer.h"
#include "slam/essential_graph.h"
#include "slam/global_ba.h"
#include "slam/map_search.h"
#include "slam/place_recognition.h"

namespace darkslam::slam {

namespace {

LoopDetectorOptions detector_options(const SlamOptions& o) {
  LoopDetectorOptions d = o.loop_detector;
  d.seed = o.seed;
  return d;
}

// Resumes local mapping when a correction leaves its scope, however it leaves.
class PauseMapping {
 public:
  explicit PauseMapping(LocalMapping& m) : m_(m) { m_.pause(); }
  ~PauseMapping() { m_.resume(); }
  PauseMapping(const PauseMapping&) = delete;
  PauseMapping& operator=(const PauseMapping&) = delete;

 private:
  LocalMapping& m_;
};

// Keeps the longest time a map lock was held in `longest`: declared right after the lock, it
// ends just before the lock does.
class HoldTimer {
 public:
  explicit HoldTimer(double& longest) : longest_(longest) {}
  ~HoldTimer() { longest_ = std::max(longest_, clock_.elapsed_ms()); }
  HoldTimer(const HoldTimer&) = delete;
  HoldTimer& operator=(const HoldTimer&) = delete;

 private:
  double& longest_;
  Stopwatch clock_;
};

constexpr double kRadToDeg = 180.0 / std::numbers::pi;
// A loop's rotation correction may be up to loop_max_rotation_share of the turn since the loop
// keyframe plus loop_turn_allowance_deg (20): a tracker that turned 90 degrees cannot have drifted 90 (a
// look-alike chart on another wall: 100 deg after 129 turned, measured), while the worst true
// loop measured corrected 67 deg after 511 (the outward gaze's repeated texture, docs).

// The loop as an event, with the rotation it corrects and the rotation the camera turned since
// the loop keyframe (the sum over the map's keyframes between the two, in id order).
LoopClosureEvent loop_event(const map::MapGuard& lock, const map::Map& map, const LoopMatch& loop) {
  map::expect_held(lock, map);
  LoopClosureEvent ev;
  ev.keyframe_id = loop.keyframe->id();
  ev.loop_keyframe_id = loop.loop_keyframe->id();
  ev.frame_index = loop.keyframe->frame_index();
  ev.loop_frame_index = loop.loop_keyframe->frame_index();
  ev.sim3_inliers = loop.sim3_inliers;
  ev.matches = loop.matches;
  ev.scale = loop.S_c_w.scale();
  std::optional<Quat> prev;
  const auto& kfs = map.keyframes();
  for (auto it = kfs.lower_bound(ev.loop_keyframe_id); it != kfs.end() && it->first <= ev.keyframe_id; ++it) {
    const Quat q = it->second->T_c_w().quat();
    if (prev) ev.turned_deg += q.angularDistance(*prev) * kRadToDeg;
    prev = q;
  }
  ev.rotation_deg = loop.S_c_w.quat().angularDistance(loop.T_c_w.quat()) * kRadToDeg;
  return ev;
}

bool plausible(const LoopClosureEvent& ev, double share, double allowance_deg) {
  return share <= 0 || ev.rotation_deg <= share * (ev.turned_deg + allowance_deg);
}

}  // namespace

LoopClosing::LoopClosing(const SlamOptions& options, const geometry::PinholeCamera& camera, LocalMapping& mapping,
                         std::shared_ptr<const place::Vocabulary> vocabulary)
    : options_(options),
      camera_(camera),
      mapping_(mapping),
      detector_(camera, std::move(vocabulary), detector_options(options)) {}

LoopClosing::~LoopClosing() { stop(); }

void LoopClosing::start() {
  if (!options_.local_mapping_thread || worker_.threaded()) return;
  worker_.start([this](KeyframeMessage& m) { process(m.map, m.keyframe); }, options_.background_thread_nice);
}

void LoopClosing::stop() {
  worker_.stop();
  std::lock_guard lock(gba_mutex_);
  if (gba_thread_.joinable()) gba_thread_.join();
}

void LoopClosing::insert_keyframe(KeyframeMessage message) {
  if (!worker_.threaded()) {
    process(message.map, message.keyframe);
    return;
  }
  worker_.post(std::move(message));
}

void LoopClosing::wait_idle() {
  worker_.wait_idle();
  std::lock_guard lock(gba_mutex_);
  if (gba_thread_.joinable()) gba_thread_.join();  // let it finish: the last correction counts
}

LoopStats LoopClosing::stats() const {
  std::lock_guard lock(stats_mutex_);
  return stats_;
}

std::optional<std::string> LoopClosing::failure() const {
  if (auto f = worker_.failure()) return f;
  std::lock_guard lock(gba_failure_mutex_);
  return gba_failure_;
}

void LoopClosing::process(const std::shared_ptr<map::Map>& map, const map::KeyFramePtr& kf) {
  if (map != map_) {
    stop_global_ba();  // of the previous map
    map_ = map;
    detector_.reset();
    merge_streak_ = {};
    seen_maps_.push_back(map);
  }
  // Per keyframe: the longest time this thread held a map lock (a global BA's thread not counted).
  longest_hold_ms_ = 0;
  struct RecordHold {
    LoopClosing& self;
    ~RecordHold() {
      std::lock_guard lock(self.stats_mutex_);
      self.stats_.lock_hold_ms.push_back(self.longest_hold_ms_);
    }
  } record_hold{*this};
  Stopwatch clock;
  std::optional<LoopMatch> loop;
  std::string why;
  size_t n_candidates = 0;
  LoopClosureEvent ev;
  VerificationCopy copy;
  {
    const map::MapLock lock(*map);
    const HoldTimer hold(longest_hold_ms_);
    const auto candidates = detector_.detect(lock, *map, kf);
    n_candidates = candidates.size();
    if (!candidates.empty()) copy = copy_for_verification(lock, kf, candidates);
  }
  if (n_candidates > 0) {  // no lock: on the copy
    loop = detector_.verify(copy, [&](VerificationCopy& c, size_t i) {
      const map::MapLock lock(*map);
      const HoldTimer hold(longest_hold_ms_);
      copy_neighbourhood(lock, c, i);
    }, why);
  }
  if (loop) {
    const map::MapLock lock(*map);
    const HoldTimer hold(longest_hold_ms_);
    ev = loop_event(lock, *map, *loop);
  }
  {
    std::lock_guard lock(stats_mutex_);
    stats_.detect_ms.push_back(clock.elapsed_ms());
  }
  if (loop && !plausible(ev, options_.loop_max_rotation_share, options_.loop_turn_allowance_deg)) {
    spdlog::info("loop refused: keyframe {} (frame {}) with keyframe {} (frame {}), {} Sim3 inliers: it would turn the "
                 "map {:.1f} deg, more than {}x the {:.1f} deg turned since + {} deg",
                 ev.keyframe_id, ev.frame_index, ev.loop_keyframe_id, ev.loop_frame_index, ev.sim3_inliers,
                 ev.rotation_deg, options_.loop_max_rotation_share, ev.turned_deg, options_.loop_turn_allowance_deg);
    std::lock_guard lock(stats_mutex_);
    stats_.refused.push_back(ev);
    return;
  }
  if (!loop) {
    if (n_candidates > 0) {
      spdlog::debug("loop closing: keyframe {} (frame {}): {} consistent candidates, none verified: {}", kf->id(),
                    kf->frame_index(), n_candidates, why);
    }
    if (try_merge(map, kf) && options_.global_ba_iterations > 0) start_global_ba(map);
    return;
  }
  spdlog::info("loop detected: keyframe {} (frame {}) with keyframe {} (frame {}): {} Sim3 inliers, {} matches, "
               "scale {:.3f}, rotation {:.1f} deg after {:.1f} deg turned",
               ev.keyframe_id, ev.frame_index, ev.loop_keyframe_id, ev.loop_frame_index, ev.sim3_inliers, ev.matches,
               ev.scale, ev.rotation_deg, ev.turned_deg);
  clock.restart();
  if (!correct_loop(*map, *loop)) {
    spdlog::info("loop not closed: keyframe {} or {} was culled meanwhile", ev.keyframe_id, ev.loop_keyframe_id);
    return;
  }
  const double correct_ms = clock.elapsed_ms();
  detector_.loop_closed_at(kf->id());
  {
    std::lock_guard lock(stats_mutex_);
    stats_.correct_ms.push_back(correct_ms);
    stats_.loops.push_back(ev);
  }
  spdlog::info("loop closed: keyframe {} with keyframe {} in {:.0f} ms", ev.keyframe_id, ev.loop_keyframe_id,
               correct_ms);
  if (options_.global_ba_iterations > 0) start_global_ba(map);
}

namespace {

struct GroupCorrection {
  EssentialGraphInput graph;
  std::vector<map::MapPointPtr> moved_points;  // keeps graph.point_corrected_by's keys alive
  size_t group = 0;
  int fused = 0;
  size_t links = 0;
};

// Steps 1-3 of a loop correction (`lock` holds `map`).
// 1. The current keyframe's covisible group moves to the loop's Sim(3): each keeps its pose
//    relative to the current keyframe (S_i_w = T_i_c * S_c_w), each point its position
//    relative to the first group keyframe that sees it.
// 2. Duplicates: the verified matches first, then the loop side's points projected into every
//    group keyframe; the loop side's point survives (it anchors the older map).
// 3. Links the loop created: each group keyframe's new neighbours, not counting the group.
GroupCorrection correct_group(const map::MapGuard& lock, map::Map& map, const LoopMatch& loop,
                              const geometry::PinholeCamera& camera, int min_covisibility_weight) {
  GroupCorrection out;
  EssentialGraphInput& eg = out.graph;
  map::KeyFrame* kf = loop.keyframe.get();
  eg.current = kf;
  eg.loop = loop.loop_keyframe.get();
  std::vector<map::KeyFrame*> group = kf->covisibles_with_weight(1);
  group.insert(group.begin(), kf);
  out.group = group.size();
  const SE3 T_w_c = kf->T_w_c();
  for (map::KeyFrame* k : group) {
    const SE3 T_k_w = k->T_c_w();
    eg.uncorrected_S_c_w[k] = Sim3(T_k_w);
    eg.corrected_S_c_w[k] = k == kf ? loop.S_c_w : Sim3(T_k_w * T_w_c) * loop.S_c_w;
  }
  std::vector<map::MapPointPtr>& moved_points = out.moved_points;
  for (map::KeyFrame* k : group) {
    const Sim3 S_w_corrected = eg.corrected_S_c_w[k].inverse();
    const Sim3& S_k_w = eg.uncorrected_S_c_w[k];
    for (const auto& p : k->points()) {
      if (!p || p->bad() || eg.point_corrected_by.count(p.get())) continue;
      p->set_position(S_w_corrected * (S_k_w * p->position()));
      eg.point_corrected_by[p.get()] = k;
      moved_points.push_back(p);
    }
  }
  for (map::KeyFrame* k : group) k->set_pose(eg.corrected_S_c_w[k].to_se3());
  for (const auto& p : moved_points) {
    if (!p->bad()) p->update_normal_and_depth();
  }

  adopt_matched_points(lock, map, *kf, loop.matched);
  for (map::KeyFrame* k : group) out.fused += fuse_points(lock, map, *k, loop.loop_points, camera, 4.0, FuseKeep::Projected);

  map::KeyFrameMap<map::KeyFrameSet> before;
  for (map::KeyFrame* k : group) {
    const auto n = k->covisibles_with_weight(1);
    before[k] = map::KeyFrameSet(n.begin(), n.end());
  }
  const std::set<map::KeyFrame*> group_set(group.begin(), group.end());
  for (map::KeyFrame* k : group) {
    k->update_connections(min_covisibility_weight);
    for (const auto& [n, w] : k->connections()) {
      if (!before[k].count(n) && !group_set.count(n)) eg.loop_connections[k].insert(n), ++out.links;
    }
  }
  return out;
}

}  // namespace

bool LoopClosing::correct_loop(map::Map& map, const LoopMatch& loop) {
  stop_global_ba();  // its result would undo this correction
  PauseMapping pause(mapping_);  // until the essential graph is merged: no keyframe comes or goes
  map::KeyFrame* kf = loop.keyframe.get();
  map::KeyFrame* loop_kf = loop.loop_keyframe.get();
  GroupCorrection corr;
  EssentialGraphProblem graph;
  {
    const map::MapLock lock(map);
    const HoldTimer hold(longest_hold_ms_);
    if (kf->bad() || loop_kf->bad()) return false;
    kf->update_connections(options_.min_covisibility_weight);
    corr = correct_group(lock, map, loop, camera_, options_.min_covisibility_weight);
    graph = essential_graph_snapshot(lock, map, corr.graph);
    kf->add_loop_edge(loop_kf);  // for later loops' graphs (this one has its edge from the links)
    loop_kf->add_loop_edge(kf);
  }
  // 4. The essential graph in Sim(3), solved without the lock: tracking goes on meanwhile.
  essential_graph_solve(graph);
  {
    const map::MapLock lock(map);
    const HoldTimer hold(longest_hold_ms_);
    essential_graph_merge(lock, map, graph);
  }
  const EssentialGraphStats& egs = graph.stats;
  {
    std::lock_guard slock(stats_mutex_);
    stats_.essential_graph_ms.push_back(egs.solve_ms);
  }
  spdlog::info("loop correction: {} keyframes moved, {} points fused, {} new links; essential graph {} keyframes, "
               "{} edges, cost {:.3g} -> {:.3g} in {:.0f} ms",
               corr.group, corr.fused, corr.links, egs.nodes, egs.edges, egs.initial_cost, egs.final_cost, egs.solve_ms);
  return true;
}

bool LoopClosing::try_merge(const std::shared_ptr<map::Map>& map, const map::KeyFramePtr& kf) {
  if (!kf->has_bow()) return false;
  const MapMergingOptions& mo = options_.merging;
  for (const auto& weak : seen_maps_) {
    const std::shared_ptr<map::Map> other = weak.lock();
    // A map of DarkSLAM.tracking.smallMapKeyframes (5) or fewer was given up by tracking as unreliable.
    if (!other || other == map || other->merged_into() || !other->database() ||
        other->n_keyframes() <= static_cast<size_t>(options_.search.small_map_keyframes))
      continue;
    Stopwatch clock;
    std::optional<LoopMatch> match;
    std::string why;
    int confirmed = 0;
    VerificationCopy copy;
    bool any = false;
    {
      const map::TwoMapLock lock(*map, *other);
      const HoldTimer hold(longest_hold_ms_);
      if (kf->bad()) return false;
      place::QueryOptions q;
      q.min_common_words_ratio = 0.8;
      // As loop detection: the lowest score among kf's covisible keyframes is what a real
      // revisit must beat.
      double min_score = 1.0;
      for (map::KeyFrame* n : kf->covisibles_with_weight(1)) {
        if (n->has_bow()) min_score = std::min(min_score, detector_.score(kf->bow(), n->bow()));
      }
      q.min_score = min_score;
      const auto candidates = grouped_candidates(lock, *other, kf->bow(), q);
      if (!candidates.empty()) copy = copy_for_verification(lock, kf, candidates), any = true;
    }
    if (any) {  // no lock: on the copy
      match = detector_.verify(copy, [&](VerificationCopy& c, size_t i) {
        const map::TwoMapLock lock(*map, *other);
        const HoldTimer hold(longest_hold_ms_);
        copy_neighbourhood(lock, c, i);
      }, why);
    }
    if (match) {
      const map::TwoMapLock lock(*map, *other);
      const HoldTimer hold(longest_hold_ms_);
      if (kf->bad()) return false;
      confirmed = confirm_in_covisible(lock, *match, camera_, static_cast<size_t>(mo.covisibles_checked), mo.min_matches);
    }
    if (!match) {
      if (merge_streak_.map_id == other->id()) merge_streak_ = {};
      continue;
    }
    merge_streak_.count = merge_streak_.map_id == other->id() ? merge_streak_.count + 1 : 1;
    merge_streak_.map_id = other->id();
    spdlog::debug("map merge: keyframe {} (frame {}) found in map {} at keyframe {} ({} Sim3 inliers, {} matches), "
                  "confirmed by {} of its covisible keyframes, {} of {} consecutive",
                  kf->id(), kf->frame_index(), other->id(), match->loop_keyframe->id(), match->sim3_inliers,
                  match->matches, confirmed, merge_streak_.count, mo.consecutive_keyframes);
    if (confirmed < mo.confirmations && merge_streak_.count < mo.consecutive_keyframes) return false;
    MapMergeEvent ev;
    EssentialGraphProblem graph;
    {
      stop_global_ba();
      PauseMapping pause(mapping_);
      {
        const map::TwoMapLock lock(*map, *other);
        const HoldTimer hold(longest_hold_ms_);
        if (kf->bad() || match->loop_keyframe->bad()) return false;
        ev = merge_maps(lock, *other, map, *match, camera_, graph, options_.min_covisibility_weight);
      }
      essential_graph_solve(graph);  // without the lock, as a loop correction's
      const map::MapLock lock(*map);
      const HoldTimer hold(longest_hold_ms_);
      essential_graph_merge(lock, *map, graph);
    }
    const EssentialGraphStats& egs = graph.stats;
    spdlog::info("map merge: map {} into map {} at keyframe {} (frame {}) / {} (frame {}): scale {:.3f}, {} keyframes "
                 "and {} points moved, {} points fused; essential graph {} keyframes, {} edges, cost {:.3g} -> {:.3g}",
                 ev.from_map, ev.into_map, ev.keyframe_id, ev.frame_index, ev.match_keyframe_id, ev.match_frame_index,
                 ev.scale, ev.moved.keyframes, ev.moved.points, ev.fused, egs.nodes, egs.edges, egs.initial_cost,
                 egs.final_cost);
    merge_streak_ = {};
    detector_.reset();
    std::lock_guard slock(stats_mutex_);
    stats_.merges.push_back(ev);
    stats_.merge_ms.push_back(clock.elapsed_ms());
    return true;
  }
  return false;
}

void LoopClosing::start_global_ba(const std::shared_ptr<map::Map>& map) {
  if (!options_.local_mapping_thread) {
    run_global_ba(map);
    return;
  }
  std::lock_guard lock(gba_mutex_);
  if (gba_thread_.joinable()) gba_thread_.join();
  abort_gba_ = false;
  gba_thread_ = std::thread([this, map] {
    lower_this_thread_priority(options_.background_thread_nice);
    try {
      run_global_ba(map);
    } catch (const std::exception& e) {
      std::lock_guard failure_lock(gba_failure_mutex_);  // not gba_mutex_: a join under it waits for this thread
      gba_failure_ = std::string("the global bundle adjustment thread failed: ") + e.what();
    }
  });
}

void LoopClosing::stop_global_ba() {
  std::lock_guard lock(gba_mutex_);
  if (!gba_thread_.joinable()) return;
  abort_gba_ = true;
  gba_thread_.join();
}

void LoopClosing::run_global_ba(const std::shared_ptr<map::Map>& map) {
  Stopwatch clock;
  GlobalBaProblem problem;
  {
    const map::MapLock lock(*map);
    problem = global_ba_snapshot(lock, *map);
  }
  const optimize::PinholeIntrinsics intr{camera_.fx(), camera_.fy(), camera_.cx(), camera_.cy()};
  if (!global_ba_solve(problem, intr, options_.global_ba_iterations, &abort_gba_, options_.ba_solver)) {
    spdlog::info("global bundle adjustment aborted (a new loop) after {:.0f} ms", clock.elapsed_ms());
    std::lock_guard slock(stats_mutex_);
    ++stats_.global_ba_aborted;
    return;
  }
  GlobalBaMergeStats merged;
  {
    PauseMapping pause(mapping_);
    const map::MapLock lock(*map);
    merged = global_ba_merge(lock, *map, problem);
  }
  const double ms = clock.elapsed_ms();
  spdlog::info("global bundle adjustment: {} keyframes, {} points in {:.0f} ms; {} keyframes and {} points created "
               "meanwhile corrected through the spanning tree",
               merged.keyframes_optimized, merged.points_optimized, ms, merged.keyframes_propagated,
               merged.points_propagated);
  std::lock_guard slock(stats_mutex_);
  ++stats_.global_ba_completed;
  stats_.global_ba_ms.push_back(ms);
}

}  // namespace darkslam::slam
