#include "sim/texture.h"

#include <algorithm>
#include <cmath>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "common/error.h"

namespace darkslam::sim {

Texture::Texture(cv::Mat reflectance, double texel_m) : texel_m_(texel_m) {
  CV_Assert(reflectance.type() == CV_8UC1 && !reflectance.empty());
  mean_ = cv::mean(reflectance)[0] / 255.0;
  levels_.push_back(std::move(reflectance));
  while (levels_.back().cols >= 4 && levels_.back().rows >= 4 && levels_.back().cols % 2 == 0 &&
         levels_.back().rows % 2 == 0) {
    cv::Mat half;
    cv::resize(levels_.back(), half, cv::Size(levels_.back().cols / 2, levels_.back().rows / 2), 0, 0, cv::INTER_AREA);
    levels_.push_back(std::move(half));
  }
}

namespace {

int uniform_int(Rng& rng, int lo, int hi) {  // inclusive
  return lo + static_cast<int>(rng.uniform() * (hi - lo + 1));
}
cv::Scalar gray(int v) { return cv::Scalar(std::clamp(v, 0, 255)); }

void blocks(cv::Mat& img, Rng& rng, cv::Rect r, int min_cell, int max_cell, int lo, int hi, int depth) {
  if (r.width <= 0 || r.height <= 0) return;
  const bool can_split = r.width >= 2 * min_cell || r.height >= 2 * min_cell;
  const bool must_split = r.width > max_cell || r.height > max_cell;
  if (can_split && (must_split || rng.uniform() < 0.55 - 0.04 * depth)) {
    const bool vertical = r.width > r.height ? rng.uniform() < 0.8 : rng.uniform() < 0.2;
    const int len = vertical ? r.width : r.height;
    if (len >= 2 * min_cell) {
      const int cut = uniform_int(rng, min_cell, len - min_cell);
      cv::Rect a = r, b = r;
      if (vertical) a.width = cut, b.x += cut, b.width -= cut;
      else a.height = cut, b.y += cut, b.height -= cut;
      blocks(img, rng, a, min_cell, max_cell, lo, hi, depth + 1);
      blocks(img, rng, b, min_cell, max_cell, lo, hi, depth + 1);
      return;
    }
  }
  // Alternate light and dark at random, keeping neighbouring cells apart in tone.
  const int tone = rng.uniform() < 0.5 ? uniform_int(rng, lo, (lo + hi) / 2 - 20) : uniform_int(rng, (lo + hi) / 2 + 20, hi);
  cv::rectangle(img, r, gray(tone), cv::FILLED);
  const int border = std::max(1, std::min(r.width, r.height) / 24);
  cv::rectangle(img, r, gray(tone > 128 ? lo : hi), border);
  // Some cells carry an inner motif: a smaller square or a cross, for corners at smaller scales.
  if (r.width > 4 * min_cell && r.height > 4 * min_cell && rng.uniform() < 0.5) {
    const int w = r.width / 3, h = r.height / 3;
    const cv::Rect inner(r.x + uniform_int(rng, w / 2, r.width - w - w / 2), r.y + uniform_int(rng, h / 2, r.height - h - h / 2), w, h);
    cv::rectangle(img, inner, gray(tone > 128 ? uniform_int(rng, lo, lo + 50) : uniform_int(rng, hi - 50, hi)), cv::FILLED);
  }
}

// Block letters from line segments (a 3x5 grid per glyph), so no font is needed.
void glyph(cv::Mat& img, Rng& rng, cv::Point at, int size, const cv::Scalar& ink) {
  const int cell = std::max(1, size / 5);
  int strokes = uniform_int(rng, 3, 5);
  for (int k = 0; k < strokes; ++k) {
    const int x0 = uniform_int(rng, 0, 2), y0 = uniform_int(rng, 0, 4);
    const bool horizontal = rng.uniform() < 0.5;
    const int x1 = horizontal ? std::min(2, x0 + uniform_int(rng, 1, 2)) : x0;
    const int y1 = horizontal ? y0 : std::min(4, y0 + uniform_int(rng, 1, 4));
    cv::rectangle(img, cv::Rect(at.x + x0 * cell, at.y + y0 * cell, (x1 - x0 + 1) * cell, (y1 - y0 + 1) * cell), ink,
                  cv::FILLED);
  }
}

}  // namespace

void paint_blocks(cv::Mat& img, Rng& rng, int min_cell, int max_cell, int lo, int hi) {
  blocks(img, rng, cv::Rect(0, 0, img.cols, img.rows), min_cell, max_cell, lo, hi, 0);
}

void paint_bricks(cv::Mat& img, Rng& rng, int brick_w, int brick_h) {
  img.setTo(gray(200));  // mortar
  const int mortar = std::max(2, brick_h / 8);
  for (int row = 0, y = 0; y < img.rows; ++row, y += brick_h) {
    const int shift = row % 2 ? brick_w / 2 : 0;
    for (int x = -shift; x < img.cols; x += brick_w) {
      const cv::Rect r(x + mortar / 2, y + mortar / 2, brick_w - mortar, brick_h - mortar);
      cv::rectangle(img, r, gray(uniform_int(rng, 40, 150)), cv::FILLED);
      // Chips and marks.
      for (int k = uniform_int(rng, 0, 3); k > 0; --k) {
        const int s = uniform_int(rng, std::max(2, brick_h / 8), std::max(3, brick_h / 3));
        cv::rectangle(img, cv::Rect(r.x + uniform_int(rng, 0, std::max(0, r.width - s)), r.y + uniform_int(rng, 0, std::max(0, r.height - s)), s, s),
                      gray(uniform_int(rng, 0, 1) ? 20 : 210), cv::FILLED);
      }
    }
  }
}

void paint_tiles(cv::Mat& img, Rng& rng, int tile) {
  img.setTo(gray(60));  // grout
  const int grout = std::max(2, tile / 30);
  for (int y = 0; y < img.rows; y += tile) {
    for (int x = 0; x < img.cols; x += tile) {
      const cv::Rect r(x + grout, y + grout, tile - 2 * grout, tile - 2 * grout);
      const int a = uniform_int(rng, 150, 235), b = uniform_int(rng, 30, 110);
      switch (uniform_int(rng, 0, 3)) {
        case 0:  // quadrants
          cv::rectangle(img, r, gray(a), cv::FILLED);
          cv::rectangle(img, cv::Rect(r.x, r.y, r.width / 2, r.height / 2), gray(b), cv::FILLED);
          cv::rectangle(img, cv::Rect(r.x + r.width / 2, r.y + r.height / 2, r.width - r.width / 2, r.height - r.height / 2), gray(b),
                        cv::FILLED);
          break;
        case 1: {  // diagonal halves
          cv::rectangle(img, r, gray(a), cv::FILLED);
          const std::vector<cv::Point> tri = {{r.x, r.y}, {r.x + r.width, r.y}, {r.x, r.y + r.height}};
          cv::fillConvexPoly(img, tri, gray(b));
          break;
        }
        case 2:  // concentric squares
          for (int k = 0, inset = 0; inset * 2 < r.width; ++k, inset += r.width / 8)
            cv::rectangle(img, cv::Rect(r.x + inset, r.y + inset, r.width - 2 * inset, r.height - 2 * inset), gray(k % 2 ? b : a),
                          cv::FILLED);
          break;
        default:  // plain with an off-centre square
          cv::rectangle(img, r, gray(b + 40), cv::FILLED);
          cv::rectangle(img, cv::Rect(r.x + uniform_int(rng, 0, r.width / 2), r.y + uniform_int(rng, 0, r.height / 2), r.width / 3, r.height / 3),
                        gray(a), cv::FILLED);
      }
    }
  }
}

void paint_books(cv::Mat& img, Rng& rng, int shelf_h) {
  img.setTo(gray(70));  // shelf back
  const int board = std::max(3, shelf_h / 10);
  for (int y = 0; y < img.rows; y += shelf_h) {
    cv::rectangle(img, cv::Rect(0, y, img.cols, board), gray(190), cv::FILLED);  // the shelf board
    for (int x = uniform_int(rng, 0, shelf_h / 4); x < img.cols;) {
      const int w = uniform_int(rng, shelf_h / 12, shelf_h / 4);
      const int h = uniform_int(rng, shelf_h * 5 / 10, shelf_h - board - 2);
      const int tone = uniform_int(rng, 20, 235);
      const cv::Rect spine(x, y + shelf_h - h, w, h);
      cv::rectangle(img, spine, gray(tone), cv::FILLED);
      // Label band and a title block on the spine.
      const cv::Scalar ink = gray(tone > 128 ? 25 : 225);
      cv::rectangle(img, cv::Rect(x, spine.y + h / 5, w, std::max(2, h / 12)), ink, cv::FILLED);
      if (w > 6) cv::rectangle(img, cv::Rect(x + w / 4, spine.y + h / 2, w / 2, h / 5), ink, cv::FILLED);
      x += w + (rng.uniform() < 0.15 ? uniform_int(rng, 2, shelf_h / 3) : 0);
    }
  }
}

void paint_posters(cv::Mat& img, Rng& rng, int count, int min_size, int max_size) {
  for (int k = 0; k < count; ++k) {
    const int w = uniform_int(rng, min_size, max_size), h = uniform_int(rng, min_size, max_size);
    if (w >= img.cols || h >= img.rows) continue;
    const cv::Rect r(uniform_int(rng, 0, img.cols - w - 1), uniform_int(rng, 0, img.rows - h - 1), w, h);
    const int paper = uniform_int(rng, 170, 240);
    cv::rectangle(img, r, gray(paper), cv::FILLED);
    cv::rectangle(img, r, gray(25), std::max(2, w / 40));  // frame
    const int letter = std::max(10, h / 8);
    // A headline, a picture block and lines of text.
    for (int x = r.x + letter / 2; x + letter < r.x + w - letter / 2; x += letter * 4 / 5) glyph(img, rng, {x, r.y + letter / 2}, letter, gray(20));
    cv::rectangle(img, cv::Rect(r.x + w / 8, r.y + h / 3, w / 2, h / 3), gray(uniform_int(rng, 20, 120)), cv::FILLED);
    cv::rectangle(img, cv::Rect(r.x + w / 8 + w / 8, r.y + h / 3 + h / 12, w / 6, h / 6), gray(uniform_int(rng, 150, 250)),
                  cv::FILLED);
    for (int y = r.y + h * 3 / 4; y + 4 < r.y + h - letter / 3; y += std::max(4, letter / 3)) {
      int x = r.x + w / 8;
      while (x < r.x + w * 7 / 8) {
        const int word = uniform_int(rng, letter / 2, letter * 2);
        cv::rectangle(img, cv::Rect(x, y, std::min(word, r.x + w * 7 / 8 - x), std::max(2, letter / 6)), gray(40), cv::FILLED);
        x += word + letter / 3;
      }
    }
  }
}

void paint_planks(cv::Mat& img, Rng& rng, int plank_w, bool vertical) {
  const int len = vertical ? img.cols : img.rows;
  for (int p = 0; p < len; p += plank_w) {
    const int tone = uniform_int(rng, 90, 200);
    const cv::Rect r = vertical ? cv::Rect(p, 0, plank_w, img.rows) : cv::Rect(0, p, img.cols, plank_w);
    cv::rectangle(img, r, gray(tone), cv::FILLED);
    cv::rectangle(img, vertical ? cv::Rect(p, 0, std::max(2, plank_w / 16), img.rows) : cv::Rect(0, p, img.cols, std::max(2, plank_w / 16)),
                  gray(25), cv::FILLED);  // gap
    // Knots (dark squares) and nail heads.
    for (int k = uniform_int(rng, 1, 4); k > 0; --k) {
      const int s = uniform_int(rng, plank_w / 6, plank_w / 3);
      const int along = uniform_int(rng, 0, (vertical ? img.rows : img.cols) - s);
      const int across = p + uniform_int(rng, plank_w / 8, std::max(plank_w / 8, plank_w - s - plank_w / 8));
      cv::rectangle(img, vertical ? cv::Rect(across, along, s, s) : cv::Rect(along, across, s, s), gray(tone - 70), cv::FILLED);
    }
  }
  // Stencilled marks across planks.
  for (int k = 0; k < 3; ++k) {
    const int size = std::max(12, plank_w / 2);
    glyph(img, rng, {uniform_int(rng, 0, std::max(0, img.cols - size)), uniform_int(rng, 0, std::max(0, img.rows - size))}, size, gray(15));
  }
}

void paint_ceiling(cv::Mat& img, Rng& rng, int panel) {
  img.setTo(gray(120));  // grid rails
  const int rail = std::max(3, panel / 25);
  for (int y = 0; y < img.rows; y += panel) {
    for (int x = 0; x < img.cols; x += panel) {
      const cv::Rect r(x + rail, y + rail, panel - 2 * rail, panel - 2 * rail);
      cv::rectangle(img, r, gray(uniform_int(rng, 190, 235)), cv::FILLED);
      if (rng.uniform() < 0.25) {  // a vent
        for (int k = r.y + panel / 6; k + panel / 20 < r.y + r.height - panel / 6; k += panel / 10)
          cv::rectangle(img, cv::Rect(r.x + panel / 6, k, r.width - panel / 3, panel / 20), gray(30), cv::FILLED);
      } else {  // perforation clusters
        for (int k = uniform_int(rng, 4, 12); k > 0; --k) {
          const int s = uniform_int(rng, 3, std::max(4, panel / 14));
          cv::rectangle(img, cv::Rect(r.x + uniform_int(rng, 0, r.width - s), r.y + uniform_int(rng, 0, r.height - s), s, s), gray(70),
                        cv::FILLED);
        }
      }
    }
  }
}

void paint_checkerboard(cv::Mat& img, cv::Point origin, int cols, int rows, int cell, std::vector<Vec2>& corners) {
  const cv::Rect margin(origin.x - cell, origin.y - cell, (cols + 2) * cell, (rows + 2) * cell);
  if ((margin & cv::Rect(0, 0, img.cols, img.rows)) != margin) fail("checkerboard does not fit its texture");
  cv::rectangle(img, margin, gray(235), cv::FILLED);
  for (int j = 0; j < rows; ++j)
    for (int i = 0; i < cols; ++i)
      cv::rectangle(img, cv::Rect(origin.x + i * cell, origin.y + j * cell, cell, cell), gray((i + j) % 2 ? 235 : 20), cv::FILLED);
  for (int j = 1; j < rows; ++j)
    for (int i = 1; i < cols; ++i) corners.emplace_back(origin.x + i * cell, origin.y + j * cell);
}

}  // namespace darkslam::sim
