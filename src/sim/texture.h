// Reflectance textures for the renderer: an 8-bit map (value / 255 = diffuse reflectance)
// covering one face, with a box-filtered mip pyramid for anti-aliased lookups, and the
// procedural painters that fill them.
//
// Texel (i, j) covers [i, i + 1) x [j, j + 1) texel units, so texel centres sit at i + 0.5;
// level l halves the resolution with a 2x2 box filter (cv::INTER_AREA), which keeps a pattern
// edge that lies on a texel boundary exactly in place at every level.
#pragma once

#include <algorithm>
#include <cmath>
#include <vector>

#include <opencv2/core/mat.hpp>

#include "common/types.h"
#include "sim/random.h"

namespace darkslam::sim {

class Texture {
 public:
  Texture() = default;
  // `reflectance`: CV_8UC1 level 0; `texel_m`: its texel size in metres.
  Texture(cv::Mat reflectance, double texel_m);

  // Reflectance in [0, 1] at face coordinates (metres from the texture origin) with a pixel
  // footprint of `footprint_m` metres (trilinear between the two nearest levels).
  float sample(double s_m, double t_m, double footprint_m) const;
  double texel_m() const { return texel_m_; }
  double mean_reflectance() const { return mean_; }
  const cv::Mat& level(int l) const { return levels_[static_cast<size_t>(l)]; }
  int levels() const { return static_cast<int>(levels_.size()); }

 private:
  float bilinear(int level, double x, double y) const;
  std::vector<cv::Mat> levels_;
  double texel_m_ = 0.005;
  double mean_ = 0.0;
};

// Inline: called for every pixel the renderer shades.
inline float Texture::bilinear(int level, double x, double y) const {
  const cv::Mat& m = levels_[static_cast<size_t>(level)];
  // Clamp to the edge texels' centres.
  x = std::clamp(x, 0.0, m.cols - 1.0);
  y = std::clamp(y, 0.0, m.rows - 1.0);
  const int x0 = std::min(static_cast<int>(x), m.cols - 2 < 0 ? 0 : m.cols - 2);
  const int y0 = std::min(static_cast<int>(y), m.rows - 2 < 0 ? 0 : m.rows - 2);
  const int x1 = std::min(x0 + 1, m.cols - 1), y1 = std::min(y0 + 1, m.rows - 1);
  const float fx = static_cast<float>(x - x0), fy = static_cast<float>(y - y0);
  const uint8_t* r0 = m.ptr<uint8_t>(y0);
  const uint8_t* r1 = m.ptr<uint8_t>(y1);
  const float top = r0[x0] + fx * (r0[x1] - r0[x0]);
  const float bottom = r1[x0] + fx * (r1[x1] - r1[x0]);
  return (top + fy * (bottom - top)) * (1.0f / 255.0f);
}

inline float Texture::sample(double s_m, double t_m, double footprint_m) const {
  // Level of detail log2(footprint / texel), piecewise linear between powers of two (exact
  // at them, continuous, monotonic): e + (m - 1) for ratio = m 2^e, m in [1, 2).
  int exponent = 0;
  const double mantissa = 2.0 * std::frexp(std::max(footprint_m / texel_m_, 1.0), &exponent);
  const double lod = (exponent - 1) + (mantissa - 1.0);
  const int max_level = levels() - 1;
  const int l0 = std::min(static_cast<int>(lod), max_level);
  const int l1 = std::min(l0 + 1, max_level);
  const float w = l0 == l1 ? 0.0f : static_cast<float>(lod - l0);
  auto at = [&](int l) {
    const double scale = 1.0 / (texel_m_ * static_cast<double>(1 << l));
    return bilinear(l, s_m * scale - 0.5, t_m * scale - 0.5);
  };
  const float a = at(l0);
  return w > 0.0f ? a + w * (at(l1) - a) : a;
}

// Painters. All draw into a CV_8UC1 reflectance map; sizes are in texels.
// Recursive rectangle subdivision with outlines, cells from `max_cell` down to `min_cell`.
void paint_blocks(cv::Mat& img, Rng& rng, int min_cell, int max_cell, int lo = 25, int hi = 230);
// Running-bond bricks with mortar and per-brick reflectance, speckled with small marks.
void paint_bricks(cv::Mat& img, Rng& rng, int brick_w, int brick_h);
// Square floor tiles, each with one of several corner-rich motifs.
void paint_tiles(cv::Mat& img, Rng& rng, int tile);
// Shelves of books: vertical spines of random width, height and tone with labels.
void paint_books(cv::Mat& img, Rng& rng, int shelf_h);
// Posters: framed rectangles with block letters and bars.
void paint_posters(cv::Mat& img, Rng& rng, int count, int min_size, int max_size);
// Wooden planks with gaps, knots and stencilled marks.
void paint_planks(cv::Mat& img, Rng& rng, int plank_w, bool vertical);
// Ceiling panels on a grid with perforations.
void paint_ceiling(cv::Mat& img, Rng& rng, int panel);
// A checkerboard of cols x rows cells of `cell` texels with its top-left at `origin` (texels),
// on a white margin of one cell; appends its inner corners (texel units) to `corners`.
void paint_checkerboard(cv::Mat& img, cv::Point origin, int cols, int rows, int cell, std::vector<Vec2>& corners);

}  // namespace darkslam::sim
