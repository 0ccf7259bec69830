// Scenes for the renderer: axis-aligned rectangles (the inside of a room, the outside of
// boxes) with reflectance textures, isotropic point lamps, and the checkerboard corners whose
// world positions are known exactly (for ground-truth checks).
//
// World frame of the room: metres, z up, origin on the floor at the centre of the room.
#pragma once

#include <cmath>
#include <optional>
#include <string>
#include <vector>

#include "common/types.h"
#include "sim/texture.h"

namespace darkslam::sim {

// A rectangle in the plane x[axis] = offset, spanning [lo, hi] on the two other axes
// u = (axis + 1) % 3 and v = (axis + 2) % 3, seen from the side its normal points to.
struct Face {
  int axis = 0;
  double offset = 0.0;
  double normal_sign = 1.0;  // normal = normal_sign * e_axis
  double u_lo = 0, u_hi = 0, v_lo = 0, v_hi = 0;
  int texture = -1;          // index into Scene::textures

  int u_axis() const { return (axis + 1) % 3; }
  int v_axis() const { return (axis + 2) % 3; }
  Vec3 normal() const {
    Vec3 n = Vec3::Zero();
    n[axis] = normal_sign;
    return n;
  }
  // World point of face coordinates (u, v) in metres from (u_lo, v_lo).
  Vec3 point(double u_m, double v_m) const;
  double area() const { return (u_hi - u_lo) * (v_hi - v_lo); }
};

struct PointLight {
  Vec3 position_w;
  double intensity_cd = 1.0;  // luminous intensity, the same in every direction [cd = lm/sr]
};

struct Ray {
  Vec3 origin_w;
  Vec3 direction_w;  // need not be unit length; hits are reported in multiples of it
};

struct Hit {
  int face = -1;
  double t = 0.0;  // distance in multiples of the ray direction
};

// A checkerboard inner corner: its exact position and the chart's cell size.
struct Landmark {
  Vec3 position_w;
  double cell_m = 0.0;
};

class Scene {
 public:
  std::vector<Face> faces;
  std::vector<Texture> textures;
  std::vector<PointLight> lights;
  std::vector<Landmark> landmarks;  // checkerboard inner corners (exact)
  Vec3 bounds_lo = Vec3::Zero(), bounds_hi = Vec3::Zero();  // the room's inside

  // Nearest face the ray meets with t > t_min (front faces only), or nullopt.
  std::optional<Hit> raycast(const Ray& ray, double t_min = 1e-6) const;
  // Direct illuminance [lx] at a point with surface normal n, from all lamps (no shadows).
  double direct_illuminance(const Vec3& p_w, const Vec3& n_w) const;
  // Mean inter-reflected illuminance [lx]: rho * Phi / (A (1 - rho)) with Phi the lamps' flux,
  // A the total surface area and rho its mean reflectance (the integrating-sphere estimate of
  // the lumen method).
  double indirect_illuminance() const;
  // Mean illuminance [lx] on the horizontal work plane 0.75 m above the floor (direct on a
  // 10 cm grid plus the inter-reflected part): what --lux sets.
  double work_plane_illuminance() const;
  // Multiplies every lamp's intensity so that work_plane_illuminance() == lux.
  void set_work_plane_illuminance(double lux);
};

// Inline: called for every pixel the renderer shades.
inline double Scene::direct_illuminance(const Vec3& p_w, const Vec3& n_w) const {
  double e = 0.0;
  for (const auto& light : lights) {
    const Vec3 to_light = light.position_w - p_w;
    const double d2 = to_light.squaredNorm();
    const double cos_incidence = n_w.dot(to_light) / std::sqrt(d2);
    if (cos_incidence > 0) e += light.intensity_cd * cos_incidence / d2;  // inverse-square law
  }
  return e;
}

// The indoor room: 6 x 5 x 2.8 m, textured walls, floor and ceiling, a table with crates in
// the middle and cabinets, shelves and boxes along the walls, four ceiling lamps. Always the
// same room (its textures come from a fixed internal seed).
Scene make_room_scene();
// Scene by name ("room"); Error for an unknown name.
Scene make_scene(const std::string& name);

}  // namespace darkslam::sim
