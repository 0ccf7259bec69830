#include "slam/global_ba.h"

#include <cassert>
#include <deque>
#include <unordered_map>

namespace darkslam::slam {

GlobalBaProblem global_ba_snapshot(const map::MapGuard& lock, const map::Map& map) {
  map::expect_held(lock, map);
  GlobalBaProblem pb;
  std::unordered_map<const map::KeyFrame*, size_t> kf_index;
  for (const auto& [id, kf] : map.keyframes()) {
    if (kf->bad()) continue;
    kf_index[kf.get()] = pb.keyframes.size();
    pb.ba_keyframes.push_back({kf->T_c_w(), pb.keyframes.empty()});  // the first keyframe is fixed
    pb.keyframes.push_back(kf);
  }
  for (const auto& [id, p] : map.points()) {
    if (p->bad()) continue;
    const size_t j = pb.points.size();
    bool any = false;
    for (const auto& [kf, idx] : p->observations()) {
      const auto it = kf_index.find(kf);
      if (it == kf_index.end()) continue;
      const auto& f = kf->features();
      pb.observations.push_back({it->second, j, f.undistorted_px[idx],
                                 f.levels.inv_sigma2[static_cast<size_t>(f.level(static_cast<int>(idx)))]});
      any = true;
    }
    if (!any) continue;
    pb.points.push_back(p);
    pb.ba_points.push_back({p->position()});
  }
  return pb;
}

bool global_ba_solve(GlobalBaProblem& pb, const optimize::PinholeIntrinsics& intrinsics, int iterations,
                     const std::atomic<bool>* abort, optimize::BaSolver solver) {
  optimize::BAOptions o;
  o.solver = solver;
  o.iterations_first = iterations;  // ORB-SLAM2: 10 iterations, robust kernel, no second pass
  o.second_pass = false;
  o.abort = abort;
  const auto r = optimize::bundle_adjust(pb.ba_keyframes, pb.ba_points, pb.observations, intrinsics, o);
  return !r.aborted;
}

size_t propagate_to_new_keyframes(const map::MapGuard& lock, const map::Map& map, KeyframeCorrections& moved) {
  map::expect_held(lock, map);
  size_t added = 0;
  std::deque<map::KeyFrame*> queue;
  for (const auto& [id, kf] : map.keyframes()) {
    if (!kf->bad() && !kf->parent()) queue.push_back(kf.get());
  }
  while (!queue.empty()) {
    map::KeyFrame* kf = queue.front();
    queue.pop_front();
    const auto parent_it = moved.find(kf);
    for (map::KeyFrame* child : kf->children()) {
      if (child->bad()) continue;
      if (!moved.count(child) && parent_it != moved.end()) {
        const SE3 T_child_parent = child->T_c_w() * parent_it->second.first.inverse();
        moved[child] = {child->T_c_w(), T_child_parent * parent_it->second.second};
        ++added;
      }
      queue.push_back(child);
    }
  }
  return added;
}

GlobalBaMergeStats global_ba_merge(const map::MapGuard& lock, map::Map& map, const GlobalBaProblem& pb) {
  map::expect_held(lock, map);
  GlobalBaMergeStats stats;
  // Pose before and after for every keyframe the result reaches.
  KeyframeCorrections moved;
  for (size_t i = 0; i < pb.keyframes.size(); ++i) {
    if (pb.keyframes[i]->bad()) continue;
    moved[pb.keyframes[i].get()] = {pb.keyframes[i]->T_c_w(), pb.ba_keyframes[i].T_c_w};
    ++stats.keyframes_optimized;
  }
  stats.keyframes_propagated = propagate_to_new_keyframes(lock, map, moved);
  for (auto& [kf, poses] : moved) kf->set_pose(poses.second);

  std::unordered_map<const map::MapPoint*, size_t> optimized;
  for (size_t j = 0; j < pb.points.size(); ++j) optimized[pb.points[j].get()] = j;
  for (const auto& [id, p] : map.points()) {
    if (p->bad()) continue;
    if (const auto it = optimized.find(p.get()); it != optimized.end()) {
      p->set_position(pb.ba_points[it->second].p_w);
      ++stats.points_optimized;
    } else if (const auto m = moved.find(p->reference_keyframe()); m != moved.end()) {
      // Created during the optimization: it moves with its reference keyframe.
      p->set_position(m->second.second.inverse() * (m->second.first * p->position()));
      ++stats.points_propagated;
    }
  }
  for (const auto& [id, p] : map.points()) {
    if (!p->bad()) p->update_normal_and_depth();
  }
  return stats;
}

}  // namespace darkslam::slam
