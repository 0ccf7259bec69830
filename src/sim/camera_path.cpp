#include "sim/camera_path.h"

#include <cmath>
#include <numbers>

#include "common/error.h"
#include "sim/random.h"

namespace darkslam::sim {

namespace {
constexpr double kPi = std::numbers::pi;
constexpr double kDeg = kPi / 180.0;

// Sum of sinusoids with random phases: smooth, zero-mean, bounded by the sum of amplitudes.
struct Wobble {
  double amplitude[3], frequency_hz[3], phase[3];
  Wobble(Rng& rng, double scale, double f_lo, double f_hi) {
    for (int k = 0; k < 3; ++k) {
      amplitude[k] = scale / (k + 1.0);
      frequency_hz[k] = rng.uniform(f_lo, f_hi) * (k + 1.0);
      phase[k] = rng.uniform(0.0, 2.0 * kPi);
    }
  }
  double operator()(double t) const {
    double v = 0.0;
    for (int k = 0; k < 3; ++k) v += amplitude[k] * std::sin(2.0 * kPi * frequency_hz[k] * t + phase[k]);
    return v;
  }
};
}  // namespace

Gaze parse_gaze(const std::string& name) {
  if (name == "centre") return Gaze::Centre;
  if (name == "forward") return Gaze::Forward;
  if (name == "outward") return Gaze::Outward;
  fail("unknown gaze '{}' (expected centre, forward or outward)", name);
}

std::string to_string(Gaze gaze) {
  switch (gaze) {
    case Gaze::Centre: return "centre";
    case Gaze::Forward: return "forward";
    case Gaze::Outward: return "outward";
  }
  return "?";
}

Vec3 RectanglePath::tangent(double s_m) const {
  constexpr double kStep_m = 1e-4;  // the path is C1 (straight pieces meet arcs tangentially)
  return (position(s_m + kStep_m) - position(s_m - kStep_m)).normalized();
}

double RectanglePath::perimeter_m() const {
  const double r = corner_radius_m;
  return 4.0 * (half_x_m - r) + 4.0 * (half_y_m - r) + 2.0 * kPi * r;
}

Vec3 RectanglePath::position(double s_m) const {
  const double r = corner_radius_m;
  const double lx = 2.0 * (half_x_m - r), ly = 2.0 * (half_y_m - r), arc = 0.5 * kPi * r;
  double s = std::fmod(s_m, perimeter_m());
  if (s < 0) s += perimeter_m();
  // Walk the pieces: half the bottom edge, corner, right edge, corner, top, corner, left,
  // corner, the other half of the bottom edge.
  struct Piece {
    double length;
    bool straight;
    Vec2 start, direction, centre;
    double angle0;
  };
  const double hx = half_x_m - r, hy = half_y_m - r;
  const Piece pieces[] = {
      {lx / 2, true, {0, -half_y_m}, {1, 0}, {}, 0},
      {arc, false, {}, {}, {hx, -hy}, -0.5 * kPi},
      {ly, true, {half_x_m, -hy}, {0, 1}, {}, 0},
      {arc, false, {}, {}, {hx, hy}, 0.0},
      {lx, true, {hx, half_y_m}, {-1, 0}, {}, 0},
      {arc, false, {}, {}, {-hx, hy}, 0.5 * kPi},
      {ly, true, {-half_x_m, hy}, {0, -1}, {}, 0},
      {arc, false, {}, {}, {-hx, -hy}, kPi},
      {lx / 2, true, {-hx, -half_y_m}, {1, 0}, {}, 0},
  };
  for (const Piece& p : pieces) {
    if (s <= p.length || &p == &pieces[8]) {
      Vec2 xy;
      if (p.straight) {
        xy = p.start + std::min(s, p.length) * p.direction;
      } else {
        const double a = p.angle0 + s / r;
        xy = p.centre + r * Vec2(std::cos(a), std::sin(a));
      }
      return {xy.x(), xy.y(), height_m};
    }
    s -= p.length;
  }
  return {0, -half_y_m, height_m};  // not reached
}

Mat33 look_at(const Vec3& eye_w, const Vec3& target_w) {
  const Vec3 z = (target_w - eye_w).normalized();
  const Vec3 x = z.cross(Vec3::UnitZ()).normalized();
  const Vec3 y = z.cross(x);
  Mat33 R_w_c;
  R_w_c.col(0) = x;
  R_w_c.col(1) = y;
  R_w_c.col(2) = z;
  return R_w_c;
}

std::vector<SE3> rectangle_trajectory(const RectanglePath& path, const std::vector<double>& t_s, double duration_s,
                                      int laps, uint64_t seed) {
  if (laps < 1) fail("laps must be >= 1");
  if (!(duration_s > 0)) fail("trajectory duration must be > 0 s");
  Rng rng(seed, Stream::Trajectory);
  // Hand-held shake (camera axes) and a slow wander of the gaze, both smooth in time.
  const Wobble roll(rng, 0.6 * path.shake_deg * kDeg, 0.15, 0.5), pitch(rng, path.shake_deg * kDeg, 0.2, 0.6),
      yaw(rng, path.shake_deg * kDeg, 0.2, 0.6);
  const Wobble gaze_x(rng, 0.25, 0.05, 0.15), gaze_y(rng, 0.2, 0.05, 0.15), gaze_z(rng, 0.08, 0.05, 0.2);
  const Wobble bob(rng, path.bob_m, 1.6, 1.9), sway(rng, 0.6 * path.bob_m, 0.7, 0.9);
  const double speed = laps * path.perimeter_m() / duration_s;
  std::vector<SE3> poses;
  for (double t : t_s) {
    const Vec3 p = path.position(speed * t);
    Vec3 look_w = path.target_w;
    if (path.gaze != Gaze::Centre) {
      const Vec3 ahead = path.tangent(speed * t);
      // Counter-clockwise seen from above: the outside is on the right.
      const Vec3 direction = path.gaze == Gaze::Forward ? ahead : Vec3(ahead.y(), -ahead.x(), 0.0);
      look_w = p + path.gaze_distance_m * direction;
      look_w.z() = path.target_w.z();
    }
    const Vec3 target = look_w + Vec3(gaze_x(t), gaze_y(t), gaze_z(t));
    const Mat33 R_w_c = look_at(p, target);
    const Mat33 shake = (Eigen::AngleAxisd(yaw(t), Vec3::UnitY()) * Eigen::AngleAxisd(pitch(t), Vec3::UnitX()) *
                         Eigen::AngleAxisd(roll(t), Vec3::UnitZ()))
                            .toRotationMatrix();
    const Vec3 offset = R_w_c.col(0) * sway(t) + Vec3::UnitZ() * bob(t);
    poses.emplace_back(Mat33(R_w_c * shake), p + offset);
  }
  return poses;
}

}  // namespace darkslam::sim
