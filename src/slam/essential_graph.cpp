#include "slam/essential_graph.h"

#include <cassert>
#include <unordered_map>
#include <utility>

#include "common/timer.h"
#include "optimize/pose_graph.h"

namespace darkslam::slam {

EssentialGraphStats optimize_essential_graph(const map::MapGuard& lock, map::Map& map, const EssentialGraphInput& in) {
  map::expect_held(lock, map);
  EssentialGraphStats stats;
  std::vector<map::KeyFrame*> kfs;
  std::unordered_map<const map::KeyFrame*, size_t> index;
  std::vector<optimize::PoseGraphNode> nodes;
  const map::KeyFrame* origin = nullptr;
  for (const auto& [id, kf] : map.keyframes()) {
    if (kf->bad()) continue;
    if (!origin) origin = kf.get();  // the lowest id: the map's first keyframe
    index[kf.get()] = kfs.size();
    kfs.push_back(kf.get());
    const auto it = in.corrected_S_c_w.find(kf.get());
    nodes.push_back({it != in.corrected_S_c_w.end() ? it->second : Sim3(kf->T_c_w()), kf.get() == origin});
  }
  const std::vector<optimize::PoseGraphNode> initial = nodes;
  // Relative measurements come from the poses before the correction where there is one: the
  // drift must not enter the measurements.
  auto before = [&](map::KeyFrame* kf) {
    const auto it = in.uncorrected_S_c_w.find(kf);
    return it != in.uncorrected_S_c_w.end() ? it->second : initial[index.at(kf)].S_c_w;
  };
  std::set<std::pair<size_t, size_t>> inserted;
  std::vector<optimize::PoseGraphEdge> edges;
  auto add_edge = [&](size_t i, size_t j, const Sim3& S_j_i) {
    inserted.insert({std::min(i, j), std::max(i, j)});
    edges.push_back({i, j, S_j_i});
  };
  auto has_edge = [&](size_t i, size_t j) { return inserted.count({std::min(i, j), std::max(i, j)}) != 0; };

  // New loop links, measured with the corrected poses (they are what the loop asserts).
  for (const auto& [kf, links] : in.loop_connections) {
    const auto ii = index.find(kf);
    if (ii == index.end()) continue;
    for (map::KeyFrame* other : links) {
      const auto jj = index.find(other);
      if (jj == index.end()) continue;
      const bool the_loop = (kf == in.current && other == in.loop) || (kf == in.loop && other == in.current);
      if (!the_loop && kf->weight(other) < in.min_covisibility_weight) continue;
      if (has_edge(ii->second, jj->second)) continue;
      add_edge(ii->second, jj->second, initial[jj->second].S_c_w * initial[ii->second].S_c_w.inverse());
    }
  }
  for (size_t i = 0; i < kfs.size(); ++i) {
    map::KeyFrame* kf = kfs[i];
    const Sim3 S_w_i = before(kf).inverse();
    auto link = [&](map::KeyFrame* other) {
      const auto jj = index.find(other);
      if (jj == index.end() || has_edge(i, jj->second)) return;
      add_edge(i, jj->second, before(other) * S_w_i);
    };
    if (kf->parent()) link(kf->parent());  // spanning tree
    for (map::KeyFrame* l : kf->loop_edges()) {
      if (l->id() < kf->id()) link(l);  // earlier loops
    }
    for (map::KeyFrame* n : kf->covisibles_with_weight(in.min_covisibility_weight)) {
      if (n->id() < kf->id()) link(n);  // strong covisibility
    }
  }
  stats.nodes = nodes.size();
  stats.edges = edges.size();
  Stopwatch clock;
  optimize::PoseGraphOptions po;
  po.iterations = in.iterations;
  const auto r = optimize::optimize_pose_graph(nodes, edges, po);
  stats.solve_ms = clock.elapsed_ms();
  stats.initial_cost = r.initial_cost;
  stats.final_cost = r.final_cost;

  // Poses: [R, t / s] of each optimized similarity.
  for (size_t i = 0; i < kfs.size(); ++i) kfs[i]->set_pose(nodes[i].S_c_w.to_se3());
  // Points follow the keyframe they were corrected with, else their reference keyframe:
  // p = S_opt^-1 * S_initial * p (both of that keyframe).
  for (const auto& [id, p] : map.points()) {
    if (p->bad()) continue;
    const map::KeyFrame* ref = p->reference_keyframe();
    if (const auto c = in.point_corrected_by.find(p.get()); c != in.point_corrected_by.end()) ref = c->second;
    const auto it = ref ? index.find(ref) : index.end();
    if (it == index.end()) continue;
    p->set_position(nodes[it->second].S_c_w.inverse() * (initial[it->second].S_c_w * p->position()));
  }
  for (const auto& [id, p] : map.points()) {
    if (!p->bad()) p->update_normal_and_depth();
  }
  return stats;
}

}  // namespace darkslam::slam
