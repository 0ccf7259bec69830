#include <gtest/gtest.h>

#include <optional>
#include <random>

#include "geometry/triangulation.h"
#include "geometry/two_view.h"

using namespace darkslam;
using namespace darkslam::geometry;

namespace {

Mat33 test_K() {
  Mat33 K;
  K << 520, 0, 320, 0, 520, 240, 0, 0, 1;
  return K;
}

double rotation_error_deg(const Mat33& a, const Mat33& b) {
  const Eigen::AngleAxisd aa(a.transpose() * b);
  return std::fabs(aa.angle()) * 180.0 / M_PI;
}

double angle_deg(const Vec3& a, const Vec3& b) {
  return std::acos(std::clamp(a.normalized().dot(b.normalized()), -1.0, 1.0)) * 180.0 / M_PI;
}

struct Scene {
  std::vector<Vec2> px1, px2;
  SE3 T_c2_c1;
  std::vector<bool> outlier;
  std::vector<double> depth1;  // true depth in the first camera
};

// Points seen by two cameras; `planar` puts them on a plane; `outlier_fraction` replaces some
// second-view observations by random pixels.
Scene make_scene(bool planar, double outlier_fraction, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1, 1);
  std::normal_distribution<double> noise(0, 0.7);
  Scene s;
  const Mat33 R = (Eigen::AngleAxisd(0.08, Vec3::UnitY()) * Eigen::AngleAxisd(-0.05, Vec3::UnitX()) *
                   Eigen::AngleAxisd(0.03, Vec3::UnitZ())).toRotationMatrix();
  s.T_c2_c1 = SE3(R, planar ? Vec3(-0.6, 0.1, 0.05) : Vec3(-0.3, 0.05, 0.04));
  const Mat33 K = test_K();
  while (s.px1.size() < 300) {
    Vec3 X;
    if (planar) {
      X = Vec3(2.0 * u(rng), 1.5 * u(rng), 0);
      X.z() = 4.0 + 0.6 * X.x() - 0.4 * X.y();  // a tilted plane
    } else {
      X = Vec3(2.0 * u(rng), 1.5 * u(rng), 4.0 + 1.5 * u(rng));
    }
    const Vec3 X2 = s.T_c2_c1 * X;
    const Vec2 a = (K * X).hnormalized(), b = (K * X2).hnormalized();
    if (a.x() < 0 || a.x() > 640 || a.y() < 0 || a.y() > 480 || b.x() < 0 || b.x() > 640 || b.y() < 0 || b.y() > 480)
      continue;
    const bool out = std::uniform_real_distribution<double>(0, 1)(rng) < outlier_fraction;
    s.px1.push_back(a + Vec2(noise(rng), noise(rng)));
    s.px2.push_back(out ? Vec2(320 + 300 * u(rng), 240 + 220 * u(rng)) : b + Vec2(noise(rng), noise(rng)));
    s.outlier.push_back(out);
    s.depth1.push_back(X.z());
  }
  return s;
}

void expect_recovered(const Scene& s, const TwoViewResult& r) {
  ASSERT_TRUE(r.ok) << r.failure;
  EXPECT_LT(rotation_error_deg(r.T_c2_c1.rotation(), s.T_c2_c1.rotation()), 1.0);
  EXPECT_LT(angle_deg(r.T_c2_c1.translation(), s.T_c2_c1.translation()), 1.0 * 3);  // direction of t
  int wrong = 0;
  for (size_t i = 0; i < s.outlier.size(); ++i) wrong += s.outlier[i] && r.triangulated[i];
  EXPECT_LE(wrong, 2) << "outliers accepted as map points";
  EXPECT_GT(r.n_triangulated, 150);
}

}  // namespace

TEST(TwoView, GeneralSceneChoosesFundamentalAndRecoversMotion) {
  const Scene s = make_scene(false, 0.15, 3);
  const TwoViewResult r = reconstruct_two_view(s.px1, s.px2, test_K());
  EXPECT_EQ(r.model, TwoViewModel::Fundamental) << "R_H " << r.score_ratio_h;
  expect_recovered(s, r);
  // Triangulated points are at the true depths up to the unknown scale (|t| = 1 here).
  const double scale = s.T_c2_c1.translation().norm();
  std::vector<double> rel;
  for (size_t i = 0; i < s.px1.size(); ++i) {
    if (r.triangulated[i]) rel.push_back(std::fabs(r.points_c1[i].z() * scale - s.depth1[i]) / s.depth1[i]);
  }
  std::sort(rel.begin(), rel.end());
  EXPECT_LT(rel[rel.size() / 2], 0.10) << "median relative depth error";
}

TEST(TwoView, PlanarSceneChoosesHomographyAndRecoversMotion) {
  const Scene s = make_scene(true, 0.1, 4);
  const TwoViewResult r = reconstruct_two_view(s.px1, s.px2, test_K());
  EXPECT_EQ(r.model, TwoViewModel::Homography) << "R_H " << r.score_ratio_h;
  expect_recovered(s, r);
}

TEST(TwoView, PureRotationIsRefusedWithAReason) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-1, 1);
  const Mat33 K = test_K();
  const Mat33 R = Eigen::AngleAxisd(0.1, Vec3::UnitY()).toRotationMatrix();
  std::vector<Vec2> a, b;
  while (a.size() < 300) {
    const Vec3 X(2 * u(rng), 1.5 * u(rng), 4 + u(rng));
    const Vec2 p = (K * X).hnormalized(), q = (K * (R * X)).hnormalized();
    if (q.x() < 0 || q.x() > 640 || q.y() < 0 || q.y() > 480) continue;
    a.push_back(p);
    b.push_back(q);
  }
  const TwoViewResult r = reconstruct_two_view(a, b, K);
  EXPECT_FALSE(r.ok);
  EXPECT_FALSE(r.failure.empty());
}

TEST(TwoView, TooFewMatches) {
  const Scene s = make_scene(false, 0, 6);
  const std::vector<Vec2> a(s.px1.begin(), s.px1.begin() + 50), b(s.px2.begin(), s.px2.begin() + 50);
  const TwoViewResult r = reconstruct_two_view(a, b, test_K());
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.failure.find("too few matches (50 < 100)"), std::string::npos) << r.failure;
}

TEST(TwoView, DeterministicForASeed) {
  const Scene s = make_scene(false, 0.2, 7);
  const TwoViewResult a = reconstruct_two_view(s.px1, s.px2, test_K());
  const TwoViewResult b = reconstruct_two_view(s.px1, s.px2, test_K());
  ASSERT_TRUE(a.ok && b.ok);
  EXPECT_EQ(a.T_c2_c1.translation(), b.T_c2_c1.translation());
  EXPECT_EQ(a.n_triangulated, b.n_triangulated);
}

TEST(Triangulation, DltRecoversPoint) {
  const Mat33 K = test_K();
  Mat34 P1 = Mat34::Zero(), Rt;
  P1.leftCols<3>() = K;
  const SE3 T(Eigen::AngleAxisd(0.1, Vec3::UnitY()).toRotationMatrix(), Vec3(-0.5, 0, 0));
  Rt = T.matrix3x4();
  const Mat34 P2 = K * Rt;
  const Vec3 X(0.4, -0.3, 3.0);
  Vec3 Y;
  ASSERT_TRUE(triangulate_dlt(P1, P2, (K * X).hnormalized(), (K * (T * X)).hnormalized(), Y));
  EXPECT_LT((X - Y).norm(), 1e-9);
  EXPECT_NEAR(parallax_rad(X, Vec3::Zero(), T.inverse().translation()),
              std::acos((X).normalized().dot((X - T.inverse().translation()).normalized())), 1e-12);
}

namespace {

// A plane facing the camera (a wall) seen from three poses. Moving towards the wall, both
// decompositions of the first pair's homography put every point in front of both cameras (the
// room's forward gaze: "two hypotheses explain 126 and 126 points"); the third pose moves in
// another direction.
struct WallScene {
  std::vector<Vec3> X_c1;
  std::vector<Vec2> px1, px2;
  std::vector<std::optional<Vec2>> px3;
  SE3 T_c2_c1, T_c3_c1;
};

WallScene make_wall(uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1, 1);
  std::normal_distribution<double> noise(0, 0.5);
  WallScene w;
  w.T_c2_c1 = SE3(Eigen::AngleAxisd(0.02, Vec3::UnitY()).toRotationMatrix(), Vec3(-0.1, 0.0, -0.3));
  w.T_c3_c1 = SE3(Eigen::AngleAxisd(-0.03, Vec3::UnitX()).toRotationMatrix(), Vec3(0.25, 0.15, -0.2));
  const Mat33 K = test_K();
  auto in_image = [](const Vec2& p) { return p.x() >= 0 && p.x() < 640 && p.y() >= 0 && p.y() < 480; };
  while (w.px1.size() < 300) {
    const Vec3 X(2.5 * u(rng), 1.8 * u(rng), 3.0);
    const Vec2 a = (K * X).hnormalized(), b = (K * (w.T_c2_c1 * X)).hnormalized();
    const Vec2 c = (K * (w.T_c3_c1 * X)).hnormalized();
    if (!in_image(a) || !in_image(b)) continue;
    w.X_c1.push_back(X);
    w.px1.push_back(a + Vec2(noise(rng), noise(rng)));
    w.px2.push_back(b + Vec2(noise(rng), noise(rng)));
    w.px3.push_back(in_image(c) ? std::optional<Vec2>(c + Vec2(noise(rng), noise(rng))) : std::nullopt);
  }
  return w;
}

}  // namespace

TEST(TwoView, RotationFromBearingsIsExact) {
  const Mat33 R = (Eigen::AngleAxisd(0.3, Vec3::UnitY()) * Eigen::AngleAxisd(-0.2, Vec3::UnitX())).toRotationMatrix();
  const std::vector<Vec3> b1 = {Vec3(0.1, 0.2, 1).normalized(), Vec3(-0.3, 0.1, 1).normalized()};
  const std::vector<Vec3> b2 = {R * b1[0], R * b1[1]};
  EXPECT_LT(rotation_error_deg(rotation_from_bearings(b1, b2), R), 1e-6);
}

// Issue 19: a pure rotation yields the rotation-only state, the rotation within 0.5 deg and no
// triangulated points.
TEST(TwoView, PureRotationGivesTheRotationOnlyState) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-1, 1);
  std::normal_distribution<double> noise(0, 0.7);
  const Mat33 K = test_K();
  const Mat33 R = (Eigen::AngleAxisd(0.12, Vec3::UnitY()) * Eigen::AngleAxisd(0.05, Vec3::UnitZ())).toRotationMatrix();
  std::vector<Vec2> a, b;
  while (a.size() < 400) {
    const Vec3 X(3 * u(rng), 2 * u(rng), 3 + 2 * u(rng));
    const Vec2 p = (K * X).hnormalized(), q = (K * (R * X)).hnormalized();
    if (p.x() < 0 || p.x() > 640 || p.y() < 0 || p.y() > 480 || q.x() < 0 || q.x() > 640 || q.y() < 0 || q.y() > 480)
      continue;
    const bool outlier = a.size() % 5 == 0;  // 20% wrong matches
    a.push_back(p + Vec2(noise(rng), noise(rng)));
    b.push_back(outlier ? Vec2(320 + 300 * u(rng), 240 + 220 * u(rng)) : q + Vec2(noise(rng), noise(rng)));
  }
  const TwoViewResult r = reconstruct_two_view(a, b, K);
  EXPECT_FALSE(r.ok);
  EXPECT_EQ(r.n_triangulated, 0);
  EXPECT_TRUE(r.rotation_only) << r.failure;
  EXPECT_NE(r.failure.find("pure rotation"), std::string::npos) << r.failure;
  EXPECT_LT(rotation_error_deg(r.R_c2_c1_rotation, R), 0.5);
}

TEST(TwoView, GeneralMotionIsNotRotationOnly) {
  const Scene s = make_scene(false, 0.15, 12);
  const TwoViewResult r = reconstruct_two_view(s.px1, s.px2, test_K());
  ASSERT_TRUE(r.ok) << r.failure;
  EXPECT_FALSE(r.rotation_only);
  EXPECT_LT(r.rotation_inliers, r.model_inliers / 2);
}

// Issue 19: a planar scene with the two-fold homography ambiguity is resolved with a third view.
TEST(TwoView, PlanarAmbiguityIsResolvedWithAThirdView) {
  const WallScene w = make_wall(21);
  const TwoViewResult r = reconstruct_two_view(w.px1, w.px2, test_K());
  ASSERT_FALSE(r.ok) << "expected the two-fold ambiguity";
  ASSERT_GE(r.ambiguous.size(), 2u) << r.failure;
  EXPECT_NE(r.failure.find("ambiguous"), std::string::npos) << r.failure;
  const ThirdViewResult t = resolve_with_third_view(r.ambiguous, w.px3, test_K(), true);
  ASSERT_TRUE(t.ok) << t.failure;
  const MotionCandidate& c = r.ambiguous[static_cast<size_t>(t.best)];
  EXPECT_LT(rotation_error_deg(c.T_c2_c1.rotation(), w.T_c2_c1.rotation()), 0.5);
  EXPECT_LT(angle_deg(c.T_c2_c1.translation(), w.T_c2_c1.translation()), 3.0);
  EXPECT_LT(rotation_error_deg(t.T_c3_c1.rotation(), w.T_c3_c1.rotation()), 0.5);
  // Same scale as the candidate: |t12| = 1 there, so t13 is scaled by 1 / |true t12|.
  const Vec3 t13 = w.T_c3_c1.translation() / w.T_c2_c1.translation().norm();
  EXPECT_LT(angle_deg(t.T_c3_c1.translation(), t13), 3.0);
  EXPECT_NEAR(t.T_c3_c1.translation().norm() / t13.norm(), 1.0, 0.05);
  const int other = t.inliers[static_cast<size_t>(1 - t.best)];
  EXPECT_LT(other, 0.6 * t.inliers[static_cast<size_t>(t.best)]) << "the wrong structure should not explain view 3";
}

TEST(TwoView, PlanarAmbiguityStaysAlongTheSameDirection) {
  WallScene w = make_wall(22);
  // A third view further along the first motion: no new information about the plane.
  const SE3 T = SE3(w.T_c2_c1.rotation(), w.T_c2_c1.translation() * 1.6);
  const Mat33 K = test_K();
  for (size_t i = 0; i < w.X_c1.size(); ++i) {
    const Vec2 c = (K * (T * w.X_c1[i])).hnormalized();
    w.px3[i] = c.x() >= 0 && c.x() < 640 && c.y() >= 0 && c.y() < 480 ? std::optional<Vec2>(c) : std::nullopt;
  }
  const TwoViewResult r = reconstruct_two_view(w.px1, w.px2, K);
  ASSERT_GE(r.ambiguous.size(), 2u) << r.failure;
  const ThirdViewResult t = resolve_with_third_view(r.ambiguous, w.px3, K, true);
  EXPECT_FALSE(t.ok) << "resolved a real ambiguity: candidate " << t.best;
}
