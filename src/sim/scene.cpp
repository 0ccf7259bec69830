#include "sim/scene.h"

#include <cmath>
#include <functional>
#include <numbers>

#include <opencv2/core.hpp>

#include "common/error.h"

namespace darkslam::sim {

Vec3 Face::point(double u_m, double v_m) const {
  Vec3 p;
  p[axis] = offset;
  p[u_axis()] = u_lo + u_m;
  p[v_axis()] = v_lo + v_m;
  return p;
}

std::optional<Hit> Scene::raycast(const Ray& ray, double t_min) const {
  std::optional<Hit> best;
  for (size_t i = 0; i < faces.size(); ++i) {
    const Face& f = faces[i];
    const double d = ray.direction_w[f.axis];
    if (d * f.normal_sign >= 0) continue;  // parallel, or seen from behind
    const double t = (f.offset - ray.origin_w[f.axis]) / d;
    if (t <= t_min || (best && t >= best->t)) continue;
    const double u = ray.origin_w[f.u_axis()] + t * ray.direction_w[f.u_axis()];
    const double v = ray.origin_w[f.v_axis()] + t * ray.direction_w[f.v_axis()];
    if (u < f.u_lo || u > f.u_hi || v < f.v_lo || v > f.v_hi) continue;
    best = Hit{static_cast<int>(i), t};
  }
  return best;
}

double Scene::indirect_illuminance() const {
  double area = 0.0, weighted = 0.0;
  for (const auto& f : faces) {
    area += f.area();
    weighted += f.area() * textures[static_cast<size_t>(f.texture)].mean_reflectance();
  }
  double flux_lm = 0.0;
  for (const auto& light : lights) flux_lm += 4.0 * std::numbers::pi * light.intensity_cd;
  const double rho = weighted / area;
  return rho * flux_lm / (area * (1.0 - rho));
}

double Scene::work_plane_illuminance() const {
  double sum = 0.0;
  int n = 0;
  for (double x = bounds_lo.x() + 0.05; x < bounds_hi.x(); x += 0.1) {
    for (double y = bounds_lo.y() + 0.05; y < bounds_hi.y(); y += 0.1) {
      sum += direct_illuminance(Vec3(x, y, bounds_lo.z() + 0.75), Vec3::UnitZ());
      ++n;
    }
  }
  return sum / n + indirect_illuminance();
}

void Scene::set_work_plane_illuminance(double lux) {
  const double scale = lux / work_plane_illuminance();
  for (auto& light : lights) light.intensity_cd *= scale;
}

namespace {

enum class Style { Blocks, DarkBlocks, Bricks, Tiles, Books, Posters, Planks, Ceiling };

// A checkerboard placed on an upright face: lower-left corner of its cells (metres from the
// face's lower-left), and its size.
struct Chart {
  double h_m, up_m;
  int cols, rows;
  double cell_m;
};

class RoomBuilder {
 public:
  explicit RoomBuilder(Scene& scene) : scene_(scene), rng_(20220601, Stream::Scene) {}

  // The inside of a box: faces look inwards.
  void room(const Vec3& lo, const Vec3& hi, double texel_m, const std::function<std::pair<Style, std::vector<Chart>>(int, double)>& style) {
    for (int axis = 0; axis < 3; ++axis) {
      for (double side : {-1.0, 1.0}) {
        Face f = face(lo, hi, axis, side > 0 ? hi[axis] : lo[axis], -side);
        auto [s, charts] = style(axis, side);
        add(f, s, texel_m, charts);
      }
    }
  }

  // The outside of a box: faces look outwards. `front_normal`/`front_style` give one face its own style.
  void box(const Vec3& lo, const Vec3& hi, Style style, double texel_m, const Vec3& front_normal = Vec3::Zero(),
           Style front_style = Style::Blocks, const std::vector<Chart>& front_charts = {}) {
    for (int axis = 0; axis < 3; ++axis) {
      for (double side : {-1.0, 1.0}) {
        if (axis == 2 && side < 0 && lo.z() <= 0.0) continue;  // standing on the floor
        Face f = face(lo, hi, axis, side > 0 ? hi[axis] : lo[axis], side);
        const bool front = f.normal() == front_normal;
        add(f, front ? front_style : style, texel_m, front ? front_charts : std::vector<Chart>{});
      }
    }
  }

 private:
  static Face face(const Vec3& lo, const Vec3& hi, int axis, double offset, double normal_sign) {
    Face f;
    f.axis = axis;
    f.offset = offset;
    f.normal_sign = normal_sign;
    f.u_lo = lo[f.u_axis()], f.u_hi = hi[f.u_axis()];
    f.v_lo = lo[f.v_axis()], f.v_hi = hi[f.v_axis()];
    return f;
  }

  void add(Face f, Style style, double texel_m, const std::vector<Chart>& charts) {
    // Paint upright: columns along the horizontal extent, rows along the vertical one. For
    // faces normal to y the face's u axis is z, so the canvas is transposed into (u, v).
    const bool transposed = f.axis == 1;
    const double h_m = transposed ? f.v_hi - f.v_lo : f.u_hi - f.u_lo;
    const double up_m = transposed ? f.u_hi - f.u_lo : f.v_hi - f.v_lo;
    auto texels = [&](double m) { return ((static_cast<int>(std::ceil(m / texel_m)) + 63) / 64) * 64; };
    cv::Mat canvas(texels(up_m), texels(h_m), CV_8UC1, cv::Scalar(128));
    const int unit = static_cast<int>(std::lround(0.01 / texel_m));  // texels per cm
    switch (style) {
      case Style::Blocks: paint_blocks(canvas, rng_, 2 * unit, 40 * unit); break;
      case Style::DarkBlocks: paint_blocks(canvas, rng_, 2 * unit, 30 * unit, 15, 140); break;
      case Style::Bricks: paint_bricks(canvas, rng_, 24 * unit, 8 * unit); break;
      case Style::Tiles: paint_tiles(canvas, rng_, 40 * unit); break;
      case Style::Books: paint_books(canvas, rng_, 36 * unit); break;
      case Style::Posters:
        paint_blocks(canvas, rng_, 4 * unit, 60 * unit, 120, 220);
        paint_posters(canvas, rng_, std::max(1, static_cast<int>(h_m * up_m * 3)), 15 * unit, 60 * unit);
        break;
      case Style::Planks: paint_planks(canvas, rng_, 12 * unit, f.axis != 2); break;
      case Style::Ceiling: paint_ceiling(canvas, rng_, 60 * unit); break;
    }
    for (const auto& c : charts) {
      std::vector<Vec2> corners;  // canvas (column, row) in texel units
      const int cell = static_cast<int>(std::lround(c.cell_m / texel_m));
      paint_checkerboard(canvas, cv::Point(static_cast<int>(std::lround(c.h_m / texel_m)), static_cast<int>(std::lround(c.up_m / texel_m))),
                         c.cols, c.rows, cell, corners);
      for (const Vec2& corner : corners) {
        const Vec2 uv = transposed ? Vec2(corner.y(), corner.x()) : corner;
        scene_.landmarks.push_back({f.point(uv.x() * texel_m, uv.y() * texel_m), cell * texel_m});
      }
    }
    cv::Mat texture = transposed ? cv::Mat(canvas.t()) : canvas;
    f.texture = static_cast<int>(scene_.textures.size());
    scene_.textures.emplace_back(texture, texel_m);
    scene_.faces.push_back(f);
  }

  Scene& scene_;
  Rng rng_;
};

}  // namespace

Scene make_room_scene() {
  Scene scene;
  scene.bounds_lo = Vec3(-3.0, -2.5, 0.0);
  scene.bounds_hi = Vec3(3.0, 2.5, 2.8);
  RoomBuilder b(scene);
  // Walls, floor and ceiling at 4 mm texels. Charts hang at eye height (0.9-1.6 m).
  b.room(scene.bounds_lo, scene.bounds_hi, 0.004, [](int axis, double side) -> std::pair<Style, std::vector<Chart>> {
    if (axis == 2) return {side < 0 ? Style::Tiles : Style::Ceiling, {}};
    if (axis == 0 && side < 0) return {Style::Bricks, {{1.2, 0.9, 7, 5, 0.1}, {3.3, 1.2, 5, 4, 0.08}}};
    if (axis == 0) return {Style::Blocks, {{0.2, 1.0, 6, 5, 0.08}, {3.5, 0.95, 7, 6, 0.06}}};
    if (side < 0) return {Style::Posters, {{0.5, 1.0, 7, 5, 0.1}, {4.1, 1.2, 5, 5, 0.08}}};
    return {Style::Planks, {{2.7, 1.0, 7, 5, 0.1}, {4.6, 1.2, 5, 4, 0.06}}};
  });
  // Furniture at 2.5 mm texels.
  const double t = 0.0025;
  b.box({-0.6, -0.4, 0.72}, {0.6, 0.4, 0.76}, Style::Planks, t);  // table top and legs
  for (double x : {-0.57, 0.52})
    for (double y : {-0.37, 0.32}) b.box({x, y, 0.0}, {x + 0.05, y + 0.05, 0.72}, Style::DarkBlocks, t);
  b.box({-0.35, -0.25, 0.76}, {-0.05, 0.05, 1.04}, Style::Planks, t, -Vec3::UnitY(), Style::Planks,
        {{0.05, 0.06, 4, 3, 0.04}});                                      // crate on the table, a chart facing south
  b.box({0.1, 0.0, 0.76}, {0.45, 0.3, 0.92}, Style::Blocks, t, Vec3::UnitX(), Style::Blocks,
        {{0.06, 0.035, 5, 3, 0.03}});                                     // box on the table, a chart facing east
  b.box({0.7, -0.7, 0.0}, {1.0, -0.35, 0.45}, Style::Blocks, t, Vec3::UnitX(), Style::Blocks,
        {{0.07, 0.12, 5, 4, 0.04}});                                      // stack of boxes, a chart facing east
  b.box({-1.0, 0.25, 0.0}, {-0.7, 0.6, 0.35}, Style::Planks, t, -Vec3::UnitX(), Style::Planks,
        {{0.08, 0.08, 4, 3, 0.04}});                                      // floor crate, a chart facing west
  b.box({0.73, -0.66, 0.45}, {0.97, -0.4, 0.68}, Style::Posters, t);
  b.box({2.45, -1.6, 0.0}, {2.95, -0.2, 1.9}, Style::Blocks, t);        // cabinet (east)
  b.box({-2.0, 2.1, 0.0}, {-0.4, 2.5, 2.0}, Style::Planks, t, -Vec3::UnitY(), Style::Books);  // bookshelf (north)
  b.box({0.3, -2.5, 0.0}, {2.0, -2.05, 0.9}, Style::DarkBlocks, t);     // sideboard (south)
  b.box({-2.95, -1.6, 0.0}, {-2.35, -0.6, 0.75}, Style::Planks, t);     // drawers (west)
  b.box({-2.95, 1.5, 0.0}, {-2.45, 2.0, 0.6}, Style::Posters, t);       // boxes in the north-west corner
  b.box({-2.9, 1.55, 0.6}, {-2.5, 1.95, 0.9}, Style::Blocks, t);
  b.box({1.9, 1.6, 0.0}, {2.15, 1.85, 2.8}, Style::Bricks, t);          // column (north-east)
  // Four ceiling lamps; their intensity is set from the requested illuminance.
  for (double x : {-1.5, 1.5})
    for (double y : {-1.25, 1.25}) scene.lights.push_back({Vec3(x, y, 2.55), 1.0});
  return scene;
}

Scene make_scene(const std::string& name) {
  if (name == "room") return make_room_scene();
  fail("unknown scene '{}' (expected room)", name);
}

}  // namespace darkslam::sim
