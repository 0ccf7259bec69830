#include "slam/essential_graph.h"

#include <cassert>
#include <utility>

#include "common/timer.h"
#include "slam/global_ba.h"

namespace darkslam::slam {

EssentialGraphProblem essential_graph_snapshot(const map::MapGuard& lock, const map::Map& map,
                                               const EssentialGraphInput& in) {
  map::expect_held(lock, map);
  EssentialGraphProblem pb;
  pb.iterations = in.iterations;
  std::unordered_map<const map::KeyFrame*, size_t> index;
  const map::KeyFrame* origin = nullptr;
  for (const auto& [id, kf] : map.keyframes()) {
    if (kf->bad()) continue;
    if (!origin) origin = kf.get();  // the lowest id: the map's first keyframe
    index[kf.get()] = pb.keyframes.size();
    pb.keyframes.push_back(kf);
    const auto it = in.corrected_S_c_w.find(kf.get());
    pb.nodes.push_back({it != in.corrected_S_c_w.end() ? it->second : Sim3(kf->T_c_w()), kf.get() == origin});
    pb.initial_S_c_w.push_back(pb.nodes.back().S_c_w);
  }
  // Relative measurements come from the poses before the correction where there is one: the
  // drift must not enter the measurements.
  auto before = [&](map::KeyFrame* kf) {
    const auto it = in.uncorrected_S_c_w.find(kf);
    return it != in.uncorrected_S_c_w.end() ? it->second : pb.initial_S_c_w[index.at(kf)];
  };
  std::set<std::pair<size_t, size_t>> inserted;
  auto add_edge = [&](size_t i, size_t j, const Sim3& S_j_i) {
    inserted.insert({std::min(i, j), std::max(i, j)});
    pb.edges.push_back({i, j, S_j_i});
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
      add_edge(ii->second, jj->second, pb.initial_S_c_w[jj->second] * pb.initial_S_c_w[ii->second].inverse());
    }
  }
  for (size_t i = 0; i < pb.keyframes.size(); ++i) {
    map::KeyFrame* kf = pb.keyframes[i].get();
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
  // Each point follows the keyframe it was corrected with, else its reference keyframe.
  for (const auto& [id, p] : map.points()) {
    if (p->bad()) continue;
    const map::KeyFrame* ref = p->reference_keyframe();
    if (const auto c = in.point_corrected_by.find(p.get()); c != in.point_corrected_by.end()) ref = c->second;
    const auto it = ref ? index.find(ref) : index.end();
    if (it != index.end()) pb.point_node[id] = it->second;
  }
  pb.stats.nodes = pb.nodes.size();
  pb.stats.edges = pb.edges.size();
  return pb;
}

void essential_graph_solve(EssentialGraphProblem& pb) {
  Stopwatch clock;
  optimize::PoseGraphOptions po;
  po.iterations = pb.iterations;
  const auto r = optimize::optimize_pose_graph(pb.nodes, pb.edges, po);
  pb.stats.solve_ms = clock.elapsed_ms();
  pb.stats.initial_cost = r.initial_cost;
  pb.stats.final_cost = r.final_cost;
}

void essential_graph_merge(const map::MapGuard& lock, map::Map& map, EssentialGraphProblem& pb) {
  map::expect_held(lock, map);
  // Poses: [R, t / s] of each optimized similarity; keyframes created meanwhile follow their
  // parent through the spanning tree.
  KeyframeCorrections moved;
  std::unordered_map<const map::KeyFrame*, size_t> node_of;
  for (size_t i = 0; i < pb.keyframes.size(); ++i) {
    node_of[pb.keyframes[i].get()] = i;
    if (!pb.keyframes[i]->bad()) moved[pb.keyframes[i].get()] = {pb.keyframes[i]->T_c_w(), pb.nodes[i].S_c_w.to_se3()};
  }
  pb.stats.keyframes_propagated = propagate_to_new_keyframes(lock, map, moved);
  for (auto& [kf, poses] : moved) kf->set_pose(poses.second);
  // Points: p = S_opt^-1 * S_initial * p (both of the node that carries it).
  for (const auto& [id, p] : map.points()) {
    if (p->bad()) continue;
    if (const auto n = pb.point_node.find(id); n != pb.point_node.end()) {
      p->set_position(pb.nodes[n->second].S_c_w.inverse() * (pb.initial_S_c_w[n->second] * p->position()));
    } else if (const auto r = node_of.find(p->reference_keyframe()); r != node_of.end()) {
      // Created meanwhile, its reference keyframe a node.
      p->set_position(pb.nodes[r->second].S_c_w.inverse() * (pb.initial_S_c_w[r->second] * p->position()));
    } else if (const auto m = moved.find(p->reference_keyframe()); m != moved.end()) {
      p->set_position(m->second.second.inverse() * (m->second.first * p->position()));
    }
  }
  for (const auto& [id, p] : map.points()) {
    if (!p->bad()) p->update_normal_and_depth();
  }
}

}  // namespace darkslam::slam
