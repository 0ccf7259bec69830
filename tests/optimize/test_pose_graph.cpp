// Sim(3) pose-graph optimization on a synthetic drifting loop: odometry with a rotation bias and
// scale drift accumulates error around a circle; one loop edge from the last pose to the first
// lets the optimizer spread the correction along the chain.
#include <gtest/gtest.h>

#include <random>

#include "optimize/pose_graph.h"

using namespace darkslam;
using namespace darkslam::optimize;

namespace {

Vec3 centre(const Sim3& S_c_w) { return S_c_w.inverse().translation(); }

struct Chain {
  std::vector<Sim3> truth;  // S_c_w, scale 1
  std::vector<PoseGraphEdge> odometry;
};

// n cameras on a circle of radius 2 m, looking outwards, measured relative motions drifted.
Chain make_chain(int n, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise(0, 1e-3);
  Chain c;
  for (int i = 0; i < n; ++i) {
    const double a = 2 * M_PI * i / n;
    const Mat33 R_w_c = Eigen::AngleAxisd(a, Vec3::UnitZ()).toRotationMatrix() *
                        Eigen::AngleAxisd(M_PI / 2, Vec3::UnitX()).toRotationMatrix();
    const SE3 T_w_c(R_w_c, Vec3(2 * std::cos(a), 2 * std::sin(a), 0));
    c.truth.emplace_back(T_w_c.inverse());
  }
  const Sim3 bias(Quat(Eigen::AngleAxisd(0.01, Vec3(0.3, 1, 0).normalized())), Vec3(0.01, 0, 0.005), 1.02);
  for (int i = 0; i + 1 < n; ++i) {
    const Sim3 true_rel = c.truth[static_cast<size_t>(i + 1)] * c.truth[static_cast<size_t>(i)].inverse();
    const Sim3 jitter(Quat(Eigen::AngleAxisd(noise(rng), Vec3::UnitY())), Vec3(noise(rng), noise(rng), noise(rng)), 1.0);
    c.odometry.push_back({static_cast<size_t>(i), static_cast<size_t>(i + 1), jitter * bias * true_rel});
  }
  return c;
}

double mean_centre_error(const std::vector<PoseGraphNode>& nodes, const std::vector<Sim3>& truth) {
  double sum = 0;
  for (size_t i = 0; i < nodes.size(); ++i) sum += (centre(nodes[i].S_c_w) - centre(truth[i])).norm();
  return sum / static_cast<double>(nodes.size());
}

}  // namespace

TEST(PoseGraph, LoopEdgeReducesDriftOfAChain) {
  const int n = 40;
  const Chain c = make_chain(n, 7);
  // Dead reckoning from the fixed first pose.
  std::vector<PoseGraphNode> nodes(static_cast<size_t>(n));
  nodes[0] = {c.truth[0], true};
  for (const auto& e : c.odometry) nodes[e.j].S_c_w = e.S_j_i * nodes[e.i].S_c_w;
  const double before = mean_centre_error(nodes, c.truth);
  ASSERT_GT(before, 0.3) << "the synthetic chain should drift";

  std::vector<PoseGraphEdge> edges = c.odometry;
  // The loop: the last camera measured against the first (as a loop's Sim(3) would).
  const size_t last = static_cast<size_t>(n - 1);
  edges.push_back({last, 0, c.truth[0] * c.truth[last].inverse()});
  const auto r = optimize_pose_graph(nodes, edges);
  const double after = mean_centre_error(nodes, c.truth);
  EXPECT_LT(r.final_cost, 0.1 * r.initial_cost);
  EXPECT_LT(after, 0.2 * before) << "mean camera-centre error " << before << " m -> " << after << " m";
  EXPECT_LT((centre(nodes[0].S_c_w) - centre(c.truth[0])).norm(), 1e-12) << "the fixed node stays";
  // The scale drift is corrected too: the last node's scale comes back near 1.
  EXPECT_NEAR(nodes[last].S_c_w.scale(), 1.0, 0.1);
}

TEST(PoseGraph, ConsistentEdgesLeaveTheGraphUnchanged) {
  const Chain c = make_chain(10, 3);
  std::vector<PoseGraphNode> nodes;
  std::vector<PoseGraphEdge> edges;
  for (size_t i = 0; i < c.truth.size(); ++i) nodes.push_back({c.truth[i], i == 0});
  for (size_t i = 0; i + 1 < c.truth.size(); ++i) edges.push_back({i, i + 1, c.truth[i + 1] * c.truth[i].inverse()});
  optimize_pose_graph(nodes, edges);
  EXPECT_LT(mean_centre_error(nodes, c.truth), 1e-6);
}
