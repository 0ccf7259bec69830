// The essential graph of a map and its optimization in Sim(3) after a loop correction
// (Mur-Artal et al. 2015, Sec. VII-D; ORB-SLAM2's OptimizeEssentialGraph): nodes are all
// keyframes, edges the spanning tree, the loop edges of earlier loops, covisibility links of
// weight >= 100 and the new links the loop created; the origin keyframe is fixed. Afterwards
// every keyframe pose and every point (through the keyframe it was corrected with, else its
// reference keyframe) follows its node.
#pragma once

#include <map>
#include <set>

#include "common/sim3.h"
#include "map/map.h"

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
};

// Optimizes and applies the result to the map (`lock` holds it).
EssentialGraphStats optimize_essential_graph(const map::MapGuard& lock, map::Map& map, const EssentialGraphInput& input);

}  // namespace darkslam::slam
