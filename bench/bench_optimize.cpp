// Local bundle adjustment at the size local mapping solves in the rendered room (docs/benchmarks.md,
// "The outward gaze in the corners": 87 ms median, p95 330 ms in a threaded run): K keyframes
// along a 2 m arc looking at points 1-4 m away, the first 5 fixed (the window's boundary), each
// point seen by about 5 keyframes with 1 px noise, poses and points perturbed, 5 % wrong matches.
#include <benchmark/benchmark.h>

#include <cmath>
#include <random>
#include <vector>

#include "optimize/bundle_adjuster.h"
#include "optimize/pose_optimizer.h"
#include "optimize/reprojection_error.h"

using namespace darkslam;
using namespace darkslam::optimize;

namespace {

struct Problem {
  std::vector<BAKeyframe> keyframes;
  std::vector<BAPoint> points;
  std::vector<BAObservation> obs;
};

Problem make_problem(int n_keyframes, int n_points) {
  const PinholeIntrinsics k{525, 525, 319.5, 239.5};
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-1, 1);
  std::normal_distribution<double> px_noise(0, 1), pose_noise(0, 0.01);
  Problem p;
  std::vector<SE3> truth;
  for (int i = 0; i < n_keyframes; ++i) {
    const double a = 0.6 * i / n_keyframes;  // yaw along the arc
    const Quat q(Eigen::AngleAxisd(a, Vec3::UnitY()));
    const Vec3 c(2.0 * i / n_keyframes, 0, 0);
    const SE3 T_w_c(q, c);
    truth.push_back(T_w_c.inverse());
  }
  for (int j = 0; j < n_points; ++j) {
    const int anchor = j % n_keyframes;
    const Vec3 p_c(1.5 * u(rng), 1.0 * u(rng), 2.5 + 1.5 * u(rng));
    const Vec3 p_w = truth[static_cast<size_t>(anchor)].inverse() * p_c;
    const size_t index = p.points.size();
    p.points.push_back({p_w + Vec3(0.02 * u(rng), 0.02 * u(rng), 0.05 * u(rng))});
    for (int i = std::max(0, anchor - 2); i <= std::min(n_keyframes - 1, anchor + 2); ++i) {
      const Vec3 c = truth[static_cast<size_t>(i)] * p_w;
      if (c.z() <= 0.1) continue;
      Vec2 uv(k.fx * c.x() / c.z() + k.cx + px_noise(rng), k.fy * c.y() / c.z() + k.cy + px_noise(rng));
      if (j % 20 == 0) uv += Vec2(30, -20);
      p.obs.push_back({static_cast<size_t>(i), index, uv, 1.0});
    }
  }
  for (int i = 0; i < n_keyframes; ++i) {
    const bool fixed = i < 5;
    SE3 T = truth[static_cast<size_t>(i)];
    if (!fixed) {
      const Quat dq(Eigen::AngleAxisd(pose_noise(rng), Vec3(u(rng), u(rng), u(rng)).normalized()));
      T = SE3(dq * T.quat(), T.translation() + Vec3(pose_noise(rng), pose_noise(rng), pose_noise(rng)));
    }
    p.keyframes.push_back({T, fixed});
  }
  return p;
}

void BM_LocalBundleAdjustment(benchmark::State& state) {
  const Problem base = make_problem(static_cast<int>(state.range(0)), static_cast<int>(state.range(1)));
  const PinholeIntrinsics k{525, 525, 319.5, 239.5};
  for (auto _ : state) {
    state.PauseTiming();
    Problem p = base;
    state.ResumeTiming();
    BAOptions o;
    o.solver = state.range(2) ? BaSolver::Schur : BaSolver::Ceres;
    const BAResult r = bundle_adjust(p.keyframes, p.points, p.obs, k, o);
    benchmark::DoNotOptimize(r.final_rms_px);
    state.counters["final_rms"] = r.final_rms_px;
    state.counters["outliers"] = r.n_outliers;
  }
  state.counters["observations"] = static_cast<double>(base.obs.size());
  state.SetLabel(state.range(2) ? "schur" : "ceres");
}

}  // namespace

// range(2): 0 Ceres, 1 the Schur-complement solver.
BENCHMARK(BM_LocalBundleAdjustment)
    ->Args({20, 3000, 0})
    ->Args({20, 3000, 1})
    ->Args({10, 1500, 0})
    ->Args({10, 1500, 1})
    ->Args({80, 7000, 0})
    ->Args({80, 7000, 1})
    ->Unit(benchmark::kMillisecond);

// One reprojection residual with its Jacobians (quaternion, translation, point), as bundle
// adjustment evaluates it: range(0) 1 = analytic (what BA uses), 0 = Ceres' autodiff of the
// same expression. The two run one after the other in the same process.
void BM_ReprojectionJacobians(benchmark::State& state) {
  const PinholeIntrinsics k{517.3, 516.5, 318.6, 255.3};
  std::unique_ptr<ceres::CostFunction> f(state.range(0) ? ReprojectionError::create(300, 200, 0.8, k)
                                                        : ReprojectionError::create_autodiff(300, 200, 0.8, k));
  double q[4] = {0.1, -0.2, 0.05, 0.97}, t[3] = {0.1, 0.2, -0.1}, p[3] = {0.3, -0.2, 2.5};
  const double* params[3] = {q, t, p};
  double r[2], jq[8], jt[6], jp[6];
  double* jac[3] = {jq, jt, jp};
  for (auto _ : state) {
    p[0] += 1e-9;  // not a constant for the compiler
    f->Evaluate(params, r, jac);
    benchmark::DoNotOptimize(r);
    benchmark::DoNotOptimize(jq);
  }
  state.SetLabel(state.range(0) ? "analytic" : "autodiff");
}
BENCHMARK(BM_ReprojectionJacobians)->Arg(0)->Arg(1);

// Tracking's pose solve (four rounds, 10 iterations each): n map points seen by a 640x480
// camera 3-7 m away, 1 px noise, 10% gross outliers, the start a motion model's few degrees
// and centimetres off. range(1): 0 Ceres (DENSE_QR, a problem per round), 1 our own 6x6 solver.
void BM_PoseOptimization(benchmark::State& state) {
  const PinholeIntrinsics k{517.3, 516.5, 318.6, 255.3};
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-1, 1);
  std::normal_distribution<double> noise(0, 1);
  const SE3 truth(Eigen::AngleAxisd(0.3, Vec3(0.2, 1, 0.1).normalized()).toRotationMatrix(), Vec3(0.2, -0.1, 0.5));
  std::vector<PoseObservation> obs;
  while (obs.size() < static_cast<size_t>(state.range(0))) {
    const Vec3 p_c(3 * u(rng), 2 * u(rng), 5 + 2 * u(rng));
    Vec2 px(k.fx * p_c.x() / p_c.z() + k.cx, k.fy * p_c.y() / p_c.z() + k.cy);
    px += obs.size() % 10 == 0 ? Vec2(40 * u(rng) + 30, 40 * u(rng) - 30) : Vec2(noise(rng), noise(rng));
    obs.push_back({truth.inverse() * p_c, px, 1.0});
  }
  const SE3 start = SE3(Eigen::AngleAxisd(0.03, Vec3::UnitX()).toRotationMatrix(), Vec3(0.03, 0.02, -0.02)) * truth;
  for (auto _ : state) {
    SE3 T = start;
    const PoseOptimizerResult r = state.range(1) ? optimize_pose(T, obs, k) : optimize_pose_ceres(T, obs, k);
    benchmark::DoNotOptimize(r.n_inliers);
    state.counters["inliers"] = r.n_inliers;
  }
  state.SetLabel(state.range(1) ? "own" : "ceres");
}
BENCHMARK(BM_PoseOptimization)->Args({300, 0})->Args({300, 1})->Args({1000, 0})->Args({1000, 1})->Unit(benchmark::kMicrosecond);

BENCHMARK_MAIN();
