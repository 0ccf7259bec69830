// Correct Rate on hand-built trajectories whose answer follows from the construction.
// Ground truth: 100 Hz over 0..10 s; estimates: 25 Hz on ground-truth stamps (so interpolation
// is exact), 1 cm off everywhere, and whatever each case adds.
#include <gtest/gtest.h>

#include <functional>

#include "common/error.h"
#include "eval/evaluate.h"

using namespace darkslam;
using namespace darkslam::eval;

namespace {

constexpr int64_t kMs = 1'000'000;

SE3 camera_at(double t_s, bool still_4_to_6 = false) {
  if (still_4_to_6 && t_s > 4.0) t_s = t_s < 6.0 ? 4.0 : t_s - 2.0;
  const Vec3 p(std::cos(t_s), std::sin(t_s), 0.1 * t_s);
  const Quat q(Eigen::AngleAxisd(0.3 * t_s, Vec3::UnitZ()) * Eigen::AngleAxisd(0.1 * t_s, Vec3::UnitX()));
  return SE3(q, p);
}

io::Trajectory ground_truth(bool still_4_to_6 = false) {
  io::Trajectory gt;
  for (int k = 0; k <= 1000; ++k) gt.push_back({k * 10 * kMs, camera_at(k * 0.01, still_4_to_6)});
  return gt;
}

// Estimate at 25 Hz over [from_ms, to_ms], skipping stamps where `keep` is false and moving each
// pose by `edit` (default: 1 cm along x).
io::Trajectory estimate(int64_t from_ms, int64_t to_ms, const std::function<bool(int64_t)>& keep = {},
                        const std::function<SE3(int64_t, const SE3&)>& edit = {}, bool still_4_to_6 = false) {
  io::Trajectory est;
  for (int64_t ms = from_ms; ms <= to_ms; ms += 40) {
    if (keep && !keep(ms)) continue;
    const SE3 T = camera_at(static_cast<double>(ms) * 1e-3, still_4_to_6);
    SE3 moved(T.quat(), T.translation() + Vec3(0.01, 0, 0));
    if (edit) moved = edit(ms, moved);
    est.push_back({ms * kMs, moved});
  }
  return est;
}

EvalOptions options() {
  EvalOptions o;
  o.align.mode = AlignMode::None;  // the estimate is already in the ground-truth frame
  o.frames = TimeSpan{0, 10'000 * kMs};
  return o;
}

CorrectRateResult cr_of(const io::Trajectory& est, const io::Trajectory& gt, const EvalOptions& o = options()) {
  return evaluate(est, gt, o).cr;
}

}  // namespace

TEST(CorrectRate, FullTrackingScoresOne) {
  const auto r = cr_of(estimate(0, 10'000), ground_truth());
  EXPECT_NEAR(r.cr, 1.0, 1e-12);
  EXPECT_NEAR(r.cr_t, 1.0, 1e-12);
  ASSERT_TRUE(r.c_ate_rmse_m);
  EXPECT_NEAR(*r.c_ate_rmse_m, 0.01, 1e-12);
}

TEST(CorrectRate, LateInitializationCountsAgainstCrButNotCrT) {
  const auto r = cr_of(estimate(3'000, 10'000), ground_truth());
  EXPECT_NEAR(r.cr, 0.7, 1e-12);
  EXPECT_NEAR(r.cr_t, 1.0, 1e-12);
}

TEST(CorrectRate, LostPeriodEarnsAtMostTheMaxPoseInterval) {
  // No pose between 4 s and 7 s (ORB-SLAM2 writes none while lost): the pose at 4 s earns 1 s.
  const auto r = cr_of(estimate(0, 10'000, [](int64_t ms) { return ms <= 4'000 || ms >= 7'000; }), ground_truth());
  EXPECT_NEAR(r.cr, 0.8, 1e-12);
  EXPECT_NEAR(r.cr_t, 0.8, 1e-12);
}

TEST(CorrectRate, GapLongerThanTheMaxPoseInterval) {
  const auto est = estimate(0, 10'000, [](int64_t ms) { return ms <= 4'000 || ms >= 5'520; });  // 1.52 s gap
  EvalOptions o = options();
  EXPECT_NEAR(cr_of(est, ground_truth(), o).cr, (10.0 - 1.52 + 1.0) / 10.0, 1e-9);
  o.cr.max_pose_interval_s = 2.0;  // now the gap is covered
  EXPECT_NEAR(cr_of(est, ground_truth(), o).cr, 1.0, 1e-12);
  o.cr.max_pose_interval_s = 0.5;
  EXPECT_NEAR(cr_of(est, ground_truth(), o).cr, (10.0 - 1.52 + 0.5) / 10.0, 1e-9);
}

TEST(CorrectRate, RepeatedPosesAreDropped) {
  // The camera stands still from 4 s to 6 s and the system repeats its pose of 4 s meanwhile
  // (frozen while lost). The repeats would be "correct"; dropped, the pose at 4 s earns 1 s.
  // The true pose at 6 s equals the one at 4 s too, so 50 poses go (4.04 .. 6.00 s) and the
  // next one is at 6.04 s: (10 - 2.04 + 1) / 10.
  const auto gt = ground_truth(true);
  const SE3 frozen = estimate(4'000, 4'000, {}, {}, true).front().T_w_c;
  const auto est = estimate(0, 10'000, {}, [&](int64_t ms, const SE3& T) { return ms > 4'000 && ms < 6'000 ? frozen : T; }, true);
  const EvalResult r = evaluate(est, gt, options());
  EXPECT_EQ(r.cr_repeated_dropped, 50u);
  EXPECT_NEAR(r.cr.cr, 0.896, 1e-9);
}

TEST(CorrectRate, WrongRelocalizedSegmentEarnsNothing) {
  // From 6 s to 8 s the system relocalized to a wrong place: 30 cm off; the rest stays correct.
  auto offset = [](int64_t ms, const SE3& T) {
    return ms >= 6'000 && ms < 8'000 ? SE3(T.quat(), T.translation() + Vec3(0, 0.3, 0)) : T;
  };
  const auto r = cr_of(estimate(0, 10'000, {}, offset), ground_truth());
  EXPECT_NEAR(r.cr, 0.8, 1e-12);
  ASSERT_TRUE(r.c_ate_rmse_m);
  EXPECT_NEAR(*r.c_ate_rmse_m, 0.01, 1e-12);  // over the correct poses only
  EXPECT_EQ(r.correct, 251u - 50u);
}

TEST(CorrectRate, WrongOrientationEarnsNothing) {
  auto turn = [](int64_t ms, const SE3& T) {
    return ms >= 6'000 && ms < 8'000 ? SE3(T.quat() * Quat(Eigen::AngleAxisd(0.2, Vec3::UnitY())), T.translation()) : T;
  };
  EXPECT_NEAR(cr_of(estimate(0, 10'000, {}, turn), ground_truth()).cr, 0.8, 1e-12);  // 11.5 deg > 10
}

TEST(CorrectRate, Sim3AlignedEstimateWithScaleKeepsOrientations) {
  // The estimate in its own frame at a quarter of the scale: Sim(3) alignment must bring
  // everything back, rotations included (s·R turned into a quaternion would not).
  Sim3 S_est_gt;
  S_est_gt.R = Eigen::AngleAxisd(1.0, Vec3(1, 2, 3).normalized()).toRotationMatrix();
  S_est_gt.t = Vec3(0.5, -1, 2);
  S_est_gt.s = 0.25;
  io::Trajectory est;
  for (int64_t ms = 0; ms <= 10'000; ms += 40) est.push_back({ms * kMs, S_est_gt.apply(camera_at(static_cast<double>(ms) * 1e-3))});
  EvalOptions o = options();
  o.align.mode = AlignMode::Sim3;
  const EvalResult r = evaluate(est, ground_truth(), o);
  EXPECT_NEAR(r.alignment.s, 4.0, 1e-9);
  EXPECT_LT(r.aoe_deg.max, 1e-6);
  EXPECT_LT(r.ate_m.max, 1e-9);
  EXPECT_NEAR(r.cr.cr, 1.0, 1e-12);
  o.align.rotation = RotationSource::Orientations;
  EXPECT_NEAR(evaluate(est, ground_truth(), o).cr.cr, 1.0, 1e-12);
}

TEST(CorrectRate, NoOverlapScoresZeroAndEvaluationSaysWhy) {
  const TimeSpan gt_span{0, 10'000 * kMs};
  const TimeSpan est_span{20'000 * kMs, 30'000 * kMs};
  const CorrectRateResult r = correct_rate(PoseErrors{}, est_span, gt_span, {});
  EXPECT_EQ(r.cr, 0.0);
  EXPECT_EQ(r.cr_t, 0.0);
  EXPECT_FALSE(r.c_ate_rmse_m);

  io::Trajectory late = estimate(0, 5'000);
  for (auto& p : late) p.t_ns += 20'000 * kMs;
  EvalOptions o = options();
  o.frames.reset();
  try {
    evaluate(late, ground_truth(), o);
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("no estimated pose has ground truth"), std::string::npos) << e.what();
  }
}

TEST(CorrectRate, ThresholdsAreInclusive) {
  PoseErrors e;
  e.t_ns = {0, 1'000 * kMs};
  e.trans_m = {0.10, 0.10};
  e.rot_deg = {10.0, 10.0};
  const auto r = correct_rate(e, {0, 1'000 * kMs}, {0, 2'000 * kMs}, {});
  EXPECT_EQ(r.correct, 2u);
  EXPECT_NEAR(r.correct_time_s, 2.0, 1e-12);  // 1 s to the next pose, then 1 s (capped) to tmax
  EXPECT_NEAR(r.cr, 1.0, 1e-12);
}

TEST(Evaluate, BadInputGivesClearErrors) {
  const auto gt = ground_truth();
  auto message = [&](const io::Trajectory& est, const io::Trajectory& g, const EvalOptions& o) -> std::string {
    try {
      evaluate(est, g, o);
    } catch (const Error& e) {
      return e.what();
    }
    return "no error";
  };
  EvalOptions o = options();
  EXPECT_NE(message({}, gt, o).find("estimated trajectory is empty"), std::string::npos);
  EXPECT_NE(message(estimate(0, 1'000), {}, o).find("ground-truth trajectory is empty"), std::string::npos);
  EXPECT_NE(message(estimate(0, 40), gt, o).find("at least 3 matched poses, got 2"), std::string::npos);
  o.frames = TimeSpan{50'000 * kMs, 60'000 * kMs};
  EXPECT_NE(message(estimate(0, 1'000), gt, o).find("no ground truth inside the frames' time span"), std::string::npos);
  // Degenerate geometry: the estimate never moves (Sim(3) cannot fit a scale).
  o = options();
  o.align.mode = AlignMode::Sim3;
  const auto still = estimate(0, 2'000, {}, [](int64_t ms, const SE3&) { return SE3(Quat::Identity(), Vec3(ms * 1e-9, 0, 0) * 0.0); });
  EXPECT_NE(message(still, gt, o).find("degenerate"), std::string::npos) << message(still, gt, o);
}
