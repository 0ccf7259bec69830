// The essential graph of a map and its optimization in Sim(3) after a loop correction
// (Mur-Artal et al. 2015, Sec. VII-D; ORB-SLAM2's OptimizeEssentialGraph): nodes are all
// keyframes, edges the spanning tree, the loop edges of earlier loops, covisibility links of
// weight >= 100 and the new links the loop created; the origin keyframe is fixed. Afterwards
// every keyframe pose and every point (through the keyframe it was corrected with, else its
// reference keyframe) follows its node.
//
// In three steps, as global BA (global_ba.h), so that only the first and the last hold the
// map mutex:
//   essential_graph_snapshot()  the nodes and edges, and which node carries each point (locked);
//   essential_graph_solve()     the pose-graph optimization on that copy (no lock);
//   essential_graph_merge()     poses and points follow their nodes (locked; the caller keeps
//                               local mapping paused from the snapshot on, so no keyframe
//                               enters or leaves the map meanwhile: one that tracking makes
//                               waits in mapping's queue). Should one have entered, it follows
//                               its spanning-tree parent and its points their reference
//                               keyframe, as in global BA's merge.
// Between snapshot and merge tracking sees the loop's covisible group already moved and the
// rest of the map not yet optimized (as ORB-SLAM2's tracking can, between CorrectLoop's
// correction and OptimizeEssentialGraph's result).
#pragma once

#include <cstdint>
#include <map>
#include <set>
#include <unordered_map>
#include <vector>

#include "common/sim3.h"
#include "map/map.h"
#include "optimize/pose_graph.h"

namespace darkslam::slam {

struct EssentialGraphInput {
  const map::KeyFrame* current = nullptr;  // the keyframe that closed the loop
  const map::KeyFrame* loop = nullptr;     // its match
  // The current keyframe's covisible group: poses after the loop correction, and before it.
  map::KeyFrameMap<Sim3> corrected_S_c_w;
  map::KeyFrameMap<Sim3> uncorrected_S_c_w;
  // Links that appeared with the loop: keyframe of the group -> newly connected keyframes.
  map::KeyFrameMap<map::KeyFrameSet> loop_connections;
  // Points moved with the correction -> the group keyframe that moved them.
  std::map<const map::MapPoint*, map::KeyFrame*> point_corrected_by;
  int min_covisibility_weight = 100;
  int iterations = 20;
};

struct EssentialGraphStats {
  size_t nodes = 0;
  size_t edges = 0;
  double initial_cost = 0;
  double final_cost = 0;
  double solve_ms = 0;
  size_t keyframes_propagated = 0;  // created between snapshot and merge
};

// A copy of the graph: nothing in it is read through the map until the merge.
struct EssentialGraphProblem {
  std::vector<map::KeyFramePtr> keyframes;          // the nodes' keyframes, in id order
  std::vector<optimize::PoseGraphNode> nodes;       // solved in place
  std::vector<Sim3> initial_S_c_w;                  // per node, before the solve
  std::vector<optimize::PoseGraphEdge> edges;
  std::unordered_map<uint64_t, size_t> point_node;  // point id -> node it was corrected with
  int iterations = 20;
  EssentialGraphStats stats;
};

// `lock` holds `map`.
EssentialGraphProblem essential_graph_snapshot(const map::MapGuard& lock, const map::Map& map,
                                               const EssentialGraphInput& input);
// No lock: works on the problem alone.
void essential_graph_solve(EssentialGraphProblem& problem);
// `lock` holds `map`; fills problem.stats.keyframes_propagated.
void essential_graph_merge(const map::MapGuard& lock, map::Map& map, EssentialGraphProblem& problem);

}  // namespace darkslam::slam
