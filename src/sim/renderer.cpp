#include "sim/renderer.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <numbers>

#include "common/error.h"

namespace darkslam::sim {

namespace {

constexpr double kNear = 0.01;  // [m] near clipping plane

// The screen rectangle a face can cover: its corners clipped to z >= kNear and projected.
bool screen_bounds(const Face& f, const SE3& T_c_w, const io::CameraParams& cam, cv::Rect& box) {
  Vec3 corners_c[4];
  const double us[4] = {f.u_lo, f.u_hi, f.u_hi, f.u_lo}, vs[4] = {f.v_lo, f.v_lo, f.v_hi, f.v_hi};
  for (int k = 0; k < 4; ++k) {
    Vec3 p;
    p[f.axis] = f.offset;
    p[f.u_axis()] = us[k];
    p[f.v_axis()] = vs[k];
    corners_c[k] = T_c_w * p;
  }
  // Sutherland-Hodgman against the near plane.
  Vec3 clipped[8];
  int n = 0;
  for (int k = 0; k < 4; ++k) {
    const Vec3& a = corners_c[k];
    const Vec3& b = corners_c[(k + 1) % 4];
    const bool a_in = a.z() >= kNear, b_in = b.z() >= kNear;
    if (a_in) clipped[n++] = a;
    if (a_in != b_in) clipped[n++] = a + (b - a) * ((kNear - a.z()) / (b.z() - a.z()));
  }
  if (n == 0) return false;
  double u_lo = 1e30, u_hi = -1e30, v_lo = 1e30, v_hi = -1e30;
  for (int k = 0; k < n; ++k) {
    const double u = cam.fx * clipped[k].x() / clipped[k].z() + cam.cx;
    const double v = cam.fy * clipped[k].y() / clipped[k].z() + cam.cy;
    u_lo = std::min(u_lo, u), u_hi = std::max(u_hi, u), v_lo = std::min(v_lo, v), v_hi = std::max(v_hi, v);
  }
  const int x0 = std::max(0, static_cast<int>(std::floor(std::max(u_lo, -1.0))) - 1);
  const int y0 = std::max(0, static_cast<int>(std::floor(std::max(v_lo, -1.0))) - 1);
  const int x1 = std::min(cam.width - 1, static_cast<int>(std::ceil(std::min(u_hi, 1e6))) + 1);
  const int y1 = std::min(cam.height - 1, static_cast<int>(std::ceil(std::min(v_hi, 1e6))) + 1);
  if (x1 < x0 || y1 < y0) return false;
  box = cv::Rect(x0, y0, x1 - x0 + 1, y1 - y0 + 1);
  return true;
}

}  // namespace

Renderer::Renderer(const Scene& scene, const io::CameraParams& camera)
    : scene_(scene), camera_(camera), indirect_lx_(scene.indirect_illuminance()) {
  if (camera.width <= 0 || camera.height <= 0 || camera.fx <= 0 || camera.fy <= 0) {
    fail("renderer needs positive image size and focal lengths");
  }
}

float Renderer::shade(int face, const Vec3& origin_w, const Vec3& direction_w, double t, double pixel_angle) const {
  const Face& f = scene_.faces[static_cast<size_t>(face)];
  const Vec3 p = origin_w + t * direction_w;
  const double range = t * direction_w.norm();
  // Footprint of the pixel on the surface: the pixel's angle times the range, stretched by the
  // obliquity (geometric mean of the two axes of the footprint ellipse).
  const double cos_view = std::max(0.05, std::abs(direction_w[f.axis]) / direction_w.norm());
  const double footprint = range * pixel_angle / std::sqrt(cos_view);
  const Texture& tex = scene_.textures[static_cast<size_t>(f.texture)];
  const float rho = tex.sample(p[f.u_axis()] - f.u_lo, p[f.v_axis()] - f.v_lo, footprint);
  const double e = scene_.direct_illuminance(p, f.normal()) + indirect_lx_;
  return static_cast<float>(rho * e / std::numbers::pi);  // Lambertian: L = rho E / pi
}

void Renderer::render(const SE3& T_w_c, cv::Mat& luminance, cv::Mat* depth_out) const {
  const int W = camera_.width, H = camera_.height;
  const SE3 T_c_w = T_w_c.inverse();
  const Vec3 o = T_w_c.translation();
  const Mat33 R = T_w_c.rotation();
  const double fx = camera_.fx, fy = camera_.fy, cx = camera_.cx, cy = camera_.cy;
  auto ray_dir = [&](double u, double v) { return Vec3(R * Vec3((u - cx) / fx, (v - cy) / fy, 1.0)); };

  struct Visible {
    int face;
    cv::Rect box;
  };
  std::vector<Visible> visible;
  for (size_t i = 0; i < scene_.faces.size(); ++i) {
    const Face& f = scene_.faces[i];
    if ((o[f.axis] - f.offset) * f.normal_sign <= 0) continue;  // seen from behind
    cv::Rect box;
    if (screen_bounds(f, T_c_w, camera_, box)) visible.push_back({static_cast<int>(i), box});
  }

  cv::Mat depth(H, W, CV_64FC1, cv::Scalar(1e30));  // in multiples of the ray direction (= camera z)
  cv::Mat face_id(H, W, CV_32SC1, cv::Scalar(-1));
  luminance.create(H, W, CV_32FC1);
  const double mean_focal = std::sqrt(fx * fy);

  tbb::parallel_for(tbb::blocked_range<int>(0, H, 8), [&](const tbb::blocked_range<int>& rows) {
    // Visibility: nearest face per pixel.
    for (const Visible& vis : visible) {
      const Face& f = scene_.faces[static_cast<size_t>(vis.face)];
      const int a = f.axis, ua = f.u_axis(), va = f.v_axis();
      const double plane = f.offset - o[a];
      const int y0 = std::max(rows.begin(), vis.box.y), y1 = std::min(rows.end(), vis.box.y + vis.box.height);
      for (int v = y0; v < y1; ++v) {
        double* drow = depth.ptr<double>(v);
        int* frow = face_id.ptr<int>(v);
        // The ray direction is affine in u along a row.
        const Vec3 d0 = ray_dir(0.0, v), du = R.col(0) / fx;
        for (int u = vis.box.x; u < vis.box.x + vis.box.width; ++u) {
          const double da = d0[a] + u * du[a];
          if (da * f.normal_sign >= 0) continue;
          const double t = plane / da;
          if (t <= kNear || t >= drow[u]) continue;
          const double pu = o[ua] + t * (d0[ua] + u * du[ua]);
          const double pv = o[va] + t * (d0[va] + u * du[va]);
          if (pu < f.u_lo || pu > f.u_hi || pv < f.v_lo || pv > f.v_hi) continue;
          drow[u] = t;
          frow[u] = vis.face;
        }
      }
    }
  });

  // Shading of the visible surface. Where a neighbour sees another face (a geometric edge),
  // the pixel is the mean of four sub-pixel rays on a rotated grid instead (anti-aliasing). A
  // sub-pixel ray can only meet faces seen in the 3x3 neighbourhood, so only those are tested.
  tbb::parallel_for(tbb::blocked_range<int>(0, H, 8), [&](const tbb::blocked_range<int>& rows) {
    constexpr double kSubPixel[4][2] = {{-0.375, -0.125}, {0.125, -0.375}, {0.375, 0.125}, {-0.125, 0.375}};
    for (int v = rows.begin(); v < rows.end(); ++v) {
      const double* drow = depth.ptr<double>(v);
      const int* frow = face_id.ptr<int>(v);
      float* lrow = luminance.ptr<float>(v);
      for (int u = 0; u < W; ++u) {
        const int me = frow[u];
        int candidates[9];
        int n = 0;
        bool edge = false;
        for (int dv = -1; dv <= 1; ++dv) {
          const int vv = v + dv;
          if (vv < 0 || vv >= H) continue;
          const int* nrow = face_id.ptr<int>(vv);
          for (int du = -1; du <= 1; ++du) {
            const int uu = u + du;
            if (uu < 0 || uu >= W) continue;
            const int other = nrow[uu];
            if (other == me) continue;
            edge = true;
            if (other >= 0 && std::find(candidates, candidates + n, other) == candidates + n) candidates[n++] = other;
          }
        }
        if (!edge) {
          if (me < 0) {
            lrow[u] = 0.0f;
            continue;
          }
          const Vec3 d = ray_dir(u, v);
          // Angle a pixel subtends along this ray: cos^1.5 of the off-axis angle over f (the
          // geometric mean of its radial and tangential extent).
          const double cos_axis = 1.0 / d.norm();
          lrow[u] = shade(me, o, d, drow[u], cos_axis * std::sqrt(cos_axis) / mean_focal);
          continue;
        }
        if (me >= 0) candidates[n++] = me;
        double sum = 0.0;
        for (const auto& offset : kSubPixel) {
          const Vec3 d = ray_dir(u + offset[0], v + offset[1]);
          int best = -1;
          double best_t = 1e30;
          for (int k = 0; k < n; ++k) {
            const Face& f = scene_.faces[static_cast<size_t>(candidates[k])];
            const double da = d[f.axis];
            if (da * f.normal_sign >= 0) continue;
            const double t = (f.offset - o[f.axis]) / da;
            if (t <= kNear || t >= best_t) continue;
            const double pu = o[f.u_axis()] + t * d[f.u_axis()], pv = o[f.v_axis()] + t * d[f.v_axis()];
            if (pu < f.u_lo || pu > f.u_hi || pv < f.v_lo || pv > f.v_hi) continue;
            best = candidates[k];
            best_t = t;
          }
          if (best >= 0) {
            const double cos_axis = 1.0 / d.norm();
            sum += shade(best, o, d, best_t, 0.5 * cos_axis * std::sqrt(cos_axis) / mean_focal);
          }
        }
        lrow[u] = static_cast<float>(sum / 4.0);
      }
    }
  });

  if (depth_out) {
    depth_out->create(H, W, CV_32FC1);
    for (int v = 0; v < H; ++v)
      for (int u = 0; u < W; ++u) {
        const double t = depth.at<double>(v, u);
        depth_out->at<float>(v, u) = t < 1e29 ? static_cast<float>(t) : 0.0f;
      }
  }
}

}  // namespace darkslam::sim
