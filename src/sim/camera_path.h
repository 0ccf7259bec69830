// Camera trajectories for the renderer.
//
// "rectangle": the paper's hand-held rectangular loop. The camera walks a rectangle with
// rounded corners around the middle of the room (3.2 x 2.4 m, corner radius 0.4 m, 1.35 m
// above the floor) at constant speed, looking towards the table in the centre with a slowly
// wandering gaze, plus hand-held shake: small smooth roll/pitch/yaw oscillations and a
// walking bob. Every lap follows the same path (the shake differs), so the sequence closes a
// loop each lap.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "common/types.h"

namespace darkslam::sim {

// Where the camera looks on the way round: at the room's centre (the table), ahead along the
// path (a robot's camera), or out at the walls (sideways).
enum class Gaze { Centre, Forward, Outward };
Gaze parse_gaze(const std::string& name);  // "centre", "forward", "outward"; Error otherwise
std::string to_string(Gaze gaze);

struct RectanglePath {
  double half_x_m = 1.6;
  double half_y_m = 1.2;
  double corner_radius_m = 0.4;
  double height_m = 1.35;
  Vec3 target_w = Vec3(0.0, 0.0, 0.8);  // where the camera looks, on average
  double shake_deg = 1.5;               // amplitude scale of the hand-held rotation shake
  double bob_m = 0.015;                 // amplitude of the vertical walking bob
  Gaze gaze = Gaze::Centre;
  double gaze_distance_m = 2.0;         // forward/outward: the point looked at, this far ahead

  double perimeter_m() const;
  // Position on the path (no shake) at arc length s (any value; wraps around), starting in
  // the middle of the edge y = -half_y and running counter-clockwise seen from above.
  Vec3 position(double s_m) const;
  // Unit direction of travel at arc length s (horizontal).
  Vec3 tangent(double s_m) const;
};

// Camera poses T_w_c at times t_s (seconds) for `laps` laps completed over `duration_s`.
// The shake is a function of `seed` and time.
std::vector<SE3> rectangle_trajectory(const RectanglePath& path, const std::vector<double>& t_s, double duration_s,
                                      int laps, uint64_t seed);

// Camera orientation looking from `eye` at `target` with the world z axis up (camera x
// right, y down, z forward, as OpenCV).
Mat33 look_at(const Vec3& eye_w, const Vec3& target_w);

}  // namespace darkslam::sim
