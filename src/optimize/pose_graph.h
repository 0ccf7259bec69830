// Pose-graph optimization in Sim(3) (Strasdat et al. 2010; ORB-SLAM2's OptimizeEssentialGraph):
// every node is a camera pose S_c_w, every edge a measured relative similarity S_j_i, taken from
// the poses before the loop was closed (or from the loop's Sim(3)). The residual of an edge is
// the error similarity E = S_j_i * S_i_w * S_j_w^-1, written as (2 vec(q_E), t_E, log s_E),
// zero when E is the identity and equal to its logarithm to first order; unit information as
// ORB-SLAM2. Fixed nodes fix the gauge (one fixed node fixes all 7 degrees of freedom).
#pragma once

#include <cstddef>
#include <vector>

#include "common/sim3.h"

namespace darkslam::optimize {

struct PoseGraphNode {
  Sim3 S_c_w;
  bool fixed = false;
};

struct PoseGraphEdge {
  size_t i = 0, j = 0;  // node indices
  Sim3 S_j_i;           // measured S_j_w * S_i_w^-1
};

struct PoseGraphOptions {
  int iterations = 20;  // ORB-SLAM2's essential graph: 20 Levenberg-Marquardt iterations
};

struct PoseGraphResult {
  double initial_cost = 0;
  double final_cost = 0;
  int iterations = 0;
};

// Optimizes the non-fixed nodes in place.
PoseGraphResult optimize_pose_graph(std::vector<PoseGraphNode>& nodes, const std::vector<PoseGraphEdge>& edges,
                                    const PoseGraphOptions& options = {});

}  // namespace darkslam::optimize
