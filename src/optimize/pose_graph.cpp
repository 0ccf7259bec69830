#include "optimize/pose_graph.h"

#include <ceres/ceres.h>

#include "optimize/sim3_residuals.h"

namespace darkslam::optimize {

namespace {

class RelativeSim3Error {
 public:
  explicit RelativeSim3Error(const Sim3& S_j_i) : S_j_i_(S_j_i) {}

  template <typename T>
  bool operator()(const T* qi, const T* ti, const T* si, const T* qj, const T* tj, const T* sj, T* r) const {
    using std::log;
    const Sim3T<T> E = Sim3T<T>::constant(S_j_i_) * Sim3T<T>::from(qi, ti, si) * Sim3T<T>::from(qj, tj, sj).inverse();
    // q and -q are the same rotation: take the one with w >= 0 so that small errors are small.
    const T sign = E.q.w() < T(0) ? T(-1) : T(1);
    r[0] = T(2) * sign * E.q.x();
    r[1] = T(2) * sign * E.q.y();
    r[2] = T(2) * sign * E.q.z();
    r[3] = E.t.x();
    r[4] = E.t.y();
    r[5] = E.t.z();
    r[6] = log(E.s);
    return true;
  }

 private:
  Sim3 S_j_i_;
};

}  // namespace

PoseGraphResult optimize_pose_graph(std::vector<PoseGraphNode>& nodes, const std::vector<PoseGraphEdge>& edges,
                                    const PoseGraphOptions& o) {
  PoseGraphResult result;
  if (nodes.empty() || edges.empty()) return result;
  std::vector<Sim3Params> params;
  params.reserve(nodes.size());
  for (const auto& n : nodes) params.emplace_back(n.S_c_w);

  ceres::Problem::Options popt;
  popt.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem problem(popt);
  ceres::EigenQuaternionManifold quat_manifold;
  std::vector<bool> used(nodes.size(), false);
  for (const auto& e : edges) {
    auto* cost = new ceres::AutoDiffCostFunction<RelativeSim3Error, 7, 4, 3, 1, 4, 3, 1>(new RelativeSim3Error(e.S_j_i));
    Sim3Params& a = params[e.i];
    Sim3Params& b = params[e.j];
    problem.AddResidualBlock(cost, nullptr, a.q, a.t, a.log_s, b.q, b.t, b.log_s);
    used[e.i] = used[e.j] = true;
  }
  for (size_t k = 0; k < nodes.size(); ++k) {
    if (!used[k]) continue;
    problem.SetManifold(params[k].q, &quat_manifold);
    if (nodes[k].fixed) {
      problem.SetParameterBlockConstant(params[k].q);
      problem.SetParameterBlockConstant(params[k].t);
      problem.SetParameterBlockConstant(params[k].log_s);
    }
  }
  ceres::Solver::Options solver;
  solver.max_num_iterations = o.iterations;
  solver.logging_type = ceres::SILENT;
  if (ceres::IsSparseLinearAlgebraLibraryTypeAvailable(ceres::SUITE_SPARSE)) {
    solver.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
    solver.sparse_linear_algebra_library_type = ceres::SUITE_SPARSE;
  } else if (ceres::IsSparseLinearAlgebraLibraryTypeAvailable(ceres::EIGEN_SPARSE)) {
    solver.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
    solver.sparse_linear_algebra_library_type = ceres::EIGEN_SPARSE;
  } else {
    solver.linear_solver_type = ceres::DENSE_QR;
  }
  ceres::Solver::Summary summary;
  ceres::Solve(solver, &problem, &summary);
  result.initial_cost = summary.initial_cost;
  result.final_cost = summary.final_cost;
  result.iterations = static_cast<int>(summary.iterations.size());
  for (size_t k = 0; k < nodes.size(); ++k) {
    if (!nodes[k].fixed && used[k]) nodes[k].S_c_w = params[k].value();
  }
  return result;
}

}  // namespace darkslam::optimize
