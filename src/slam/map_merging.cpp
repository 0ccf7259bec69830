#include "slam/map_merging.h"


#include <algorithm>
#include <cassert>
#include <set>

#include "slam/map_search.h"

namespace darkslam::slam {

MapMoveCounts move_map(const map::TwoMapLock& lock, map::Map& from, const std::shared_ptr<map::Map>& into,
                       const Sim3& S_into_from) {
  map::expect_held(lock, from);
  map::expect_held(lock, *into);
  MapMoveCounts n;
  const Sim3 S_from_into = S_into_from.inverse();
  map::KeyFrame* into_root = nullptr;
  for (const auto& [id, kf] : into->keyframes()) {
    if (!kf->parent() && !kf->bad()) {
      into_root = kf.get();
      break;
    }
  }
  for (const auto& [id, kf] : from.take_keyframes(lock)) {
    kf->move_to_world(S_from_into);
    // One spanning tree: from's root (its first keyframe, the lowest ids of the run so far) under
    // into's root. Parents keep smaller ids than children inside each part, and culling picks
    // new parents of smaller ids, so no cycle can form.
    if (!kf->parent() && into_root) kf->set_parent(into_root);
    into->add_keyframe(kf);
    ++n.keyframes;
  }
  // The culled keyframes' poses relative to their parents, in into's units.
  auto retired = from.take_retired(lock);
  for (auto& [id, r] : retired) r.T_c_parent = SE3(r.T_c_parent.quat(), r.T_c_parent.translation() / S_from_into.scale());
  into->adopt_retired(lock, retired);
  for (const auto& [id, p] : from.take_points(lock)) {
    p->set_position(S_into_from * p->position());
    into->add_point(p);
    ++n.points;
  }
  for (const auto& [id, p] : into->points()) {
    if (!p->bad()) p->update_normal_and_depth();
  }
  from.set_merged_into(into, S_into_from.scale());
  return n;
}

int confirm_in_covisible(const map::TwoMapLock& /*lock: the proof*/, const LoopMatch& match,
                         const geometry::PinholeCamera& camera, size_t n, int min_matches) {
  int confirmed = 0;
  const SE3 T_w_c = match.keyframe->T_w_c();
  for (map::KeyFrame* k : match.keyframe->best_covisibles(n)) {
    if (k->bad()) continue;
    // k's pose in the earlier map's world, at that map's scale.
    const SE3 T_k_other = (Sim3(k->T_c_w() * T_w_c) * match.S_c_w).to_se3();
    std::vector<feature::ProjectionQuery> queries;
    for (const auto& p : match.loop_points) {
      if (!p || p->bad()) continue;
      const auto pred = predict_in_view(*p, T_k_other, k->features(), camera);
      if (!pred) continue;
      queries.push_back(projection_query(*p, *pred));
    }
    feature::ProjectionSearchOptions so;
    so.radius = 3.0;
    so.levels_below = 1;
    so.levels_above = 1;
    so.max_distance = feature::TH_LOW;
    so.nn_ratio = 0.9;
    const auto m = feature::search_by_projection(queries, k->features(), so);
    const auto found = std::count_if(m.begin(), m.end(), [](int i) { return i >= 0; });
    if (found >= min_matches) ++confirmed;
  }
  return confirmed;
}

MapMergeEvent merge_maps(const map::TwoMapLock& lock, map::Map& from, const std::shared_ptr<map::Map>& into,
                         const LoopMatch& match, const geometry::PinholeCamera& camera, EssentialGraphProblem& graph,
                         int min_covisibility_weight) {
  MapMergeEvent ev;
  map::KeyFrame* kf = match.keyframe.get();
  map::KeyFrame* other = match.loop_keyframe.get();
  ev.from_map = from.id();
  ev.into_map = into->id();
  ev.keyframe_id = kf->id();
  ev.match_keyframe_id = other->id();
  ev.frame_index = kf->frame_index();
  ev.match_frame_index = other->frame_index();
  ev.sim3_inliers = match.sim3_inliers;
  ev.matches = match.matches;
  // p_from = S_c_w(from)^-1 * T_c_w(into) * p_into.
  const Sim3 S_from_into = match.S_c_w.inverse() * Sim3(kf->T_c_w());
  const Sim3 S_into_from = S_from_into.inverse();
  ev.scale = S_into_from.scale();
  std::set<map::KeyFrame*> moved;
  for (const auto& [id, k] : from.keyframes()) moved.insert(k.get());
  ev.moved = move_map(lock, from, into, S_into_from);

  // The seam: the verified matches first, then from's points projected into kf's covisible
  // group; the earlier map's point survives, as in a loop correction.
  adopt_matched_points(lock, *into, *kf, match.matched);
  std::vector<map::KeyFrame*> group = kf->covisibles_with_weight(1);
  group.insert(group.begin(), kf);
  for (map::KeyFrame* k : group) ev.fused += fuse_points(lock, *into, *k, match.loop_points, camera, 4.0, FuseKeep::Projected);

  // Links across the seam, then the essential graph over both parts.
  EssentialGraphInput eg;
  eg.current = kf;
  eg.loop = other;
  for (map::KeyFrame* k : group) {
    k->update_connections(min_covisibility_weight);
    for (const auto& [n, w] : k->connections()) {
      if (moved.count(n)) eg.loop_connections[k].insert(n);
    }
  }
  eg.loop_connections[kf].insert(other);
  graph = essential_graph_snapshot(lock, *into, eg);
  kf->add_loop_edge(other);  // after the snapshot: the graph has the seam's edge from the links
  other->add_loop_edge(kf);
  return ev;
}

}  // namespace darkslam::slam
