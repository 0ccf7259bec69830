#include "feature/orb_extractor.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <fmt/format.h>
#include <opencv2/features2d.hpp>
#include <opencv2/imgproc.hpp>

#include "common/error.h"
#include "common/stats.h"
#include "feature/orb_descriptor.h"
#include "feature/quadtree.h"

namespace darkslam::feature {

namespace {
constexpr int kFastRadius = 3;  // cv::FAST ignores this many pixels at the border of its input

// Standard deviation of the intensities in `rect` (population).
double intensity_std(const cv::Mat& image, const cv::Rect& rect) {
  uint64_t sum = 0, sum_sq = 0;
  for (int y = rect.y; y < rect.y + rect.height; ++y) {
    const uchar* p = image.ptr<uchar>(y) + rect.x;
    uint32_t row_sum = 0, row_sq = 0;
    for (int x = 0; x < rect.width; ++x) {
      row_sum += p[x];
      row_sq += static_cast<uint32_t>(p[x]) * p[x];
    }
    sum += row_sum;
    sum_sq += row_sq;
  }
  const double n = static_cast<double>(rect.area());
  const double mean = static_cast<double>(sum) / n;
  return std::sqrt(std::max(0.0, static_cast<double>(sum_sq) / n - mean * mean));
}
}  // namespace

double level_noise_sigma(const cv::Mat& gray, int step) {
  constexpr int kR = 3, kMax = 4 * 255 + 1;
  if (gray.rows <= 2 * kR || gray.cols <= 2 * kR) return 0.0;
  std::vector<uint32_t> hist(kMax, 0);
  for (int y = kR; y < gray.rows - kR; y += step) {
    const uchar* up = gray.ptr<uchar>(y - kR);
    const uchar* mid = gray.ptr<uchar>(y);
    const uchar* down = gray.ptr<uchar>(y + kR);
    for (int x = kR; x < gray.cols - kR; x += step) {
      const int r = up[x] + down[x] + mid[x - kR] + mid[x + kR] - 4 * mid[x];
      ++hist[static_cast<size_t>(std::min(kMax - 1, std::abs(r)))];
    }
  }
  return histogram_quantile(hist.data(), hist.size(), 0.5, true) * 1.482602218505602 / std::sqrt(20.0);
}

std::string to_string(DescriptorBackend backend) {
  return backend == DescriptorBackend::OpenCV ? "opencv" : "builtin";
}

const io::OptionTable<OrbExtractorOptions>& OrbExtractorOptions::option_table() {
  using O = OrbExtractorOptions;
  static const io::OptionTable<O> table = [] {
    io::OptionTable<O> t;
    const int max = std::numeric_limits<int>::max();
    t.push_back(io::integer_option<O>("ORBextractor.nFeatures", DARKSLAM_FIELD(n_features), 1, max,
                                      "features per image, over all levels (unset: 1000 per 640x480, at least 300)"));
    t.push_back(io::number_option<O>("ORBextractor.scaleFactor", DARKSLAM_FIELD(scale_factor), io::above(1),
                                     "scale between pyramid levels"));
    t.push_back(io::integer_option<O>("ORBextractor.nLevels", DARKSLAM_FIELD(n_levels), 1, 32,
                                      "pyramid levels (unset: 8, fewer when the coarsest would be under 100 px)"));
    t.push_back(io::integer_option<O>("ORBextractor.iniThFAST", DARKSLAM_FIELD(ini_th_fast), 1, 255,
                                      "first FAST threshold of a cell"));
    t.push_back(io::integer_option<O>("ORBextractor.minThFAST", DARKSLAM_FIELD(min_th_fast), 1, 255,
                                      "fallback FAST threshold where a cell finds nothing (at most iniThFAST)"));
    t.push_back(io::integer_option<O>("ORBextractor.cellSize", DARKSLAM_FIELD(cell_size), 8, max,
                                      "side of a FAST cell, px (unset: 30 at 640x480, with the image's share, 15 to 45)"));
    t.push_back(io::flag_option<O>("ORBextractor.adaptiveThreshold", DARKSLAM_FIELD(adaptive_threshold),
                                   "FAST thresholds lowered per cell with the cell's contrast"));
    t.push_back(io::number_option<O>("ORBextractor.adaptiveRatio", DARKSLAM_FIELD(adaptive_ratio), io::above(0),
                                     "adaptive first threshold per unit of the cell's intensity deviation"));
    t.push_back(io::integer_option<O>("ORBextractor.adaptiveMinThFAST", DARKSLAM_FIELD(adaptive_min_th), 1, 255,
                                      "floor of the adaptive thresholds (at most minThFAST)"));
    t.push_back(io::flag_option<O>("ORBextractor.noiseAware", DARKSLAM_FIELD(noise_aware),
                                   "FAST thresholds kept above the noise measured on each level"));
    t.push_back(io::number_option<O>("ORBextractor.noiseFactorIni", DARKSLAM_FIELD(noise_ini_factor), io::above(0),
                                     "first threshold at least this many noise sigmas"));
    t.push_back(io::number_option<O>("ORBextractor.noiseFactorMin", DARKSLAM_FIELD(noise_min_factor), io::above(0),
                                     "fallback threshold at least this many noise sigmas (at most noiseFactorIni)"));
    t.push_back(io::number_option<O>("ORBextractor.noiseFactorStructured", DARKSLAM_FIELD(noise_structured_factor), io::at_least(0),
                                     "with noiseFlatCellSigmas > 0: the fallback floor, in noise sigmas, of a cell with structure"));
    t.push_back(io::number_option<O>("ORBextractor.noiseFlatCellSigmas", DARKSLAM_FIELD(noise_flat_sigmas), io::at_least(0),
                                     "noiseFactorMin's floor only in cells whose intensity deviation is under this many noise sigmas (0: every cell)"));
    t.push_back(io::number_option<O>("ORBextractor.quadtreeOversample", DARKSLAM_FIELD(quadtree_oversample),
                                     io::at_least(1),
                                     "quadtree nodes per feature, strongest kept (1: ORB-SLAM2's even spread)"));
    t.push_back(io::flag_option<O>("ORBextractor.levelsByArea", DARKSLAM_FIELD(per_level_by_area),
                                   "features per level by area (0: by 1/scale, as ORB-SLAM2)"));
    t.push_back(io::choice_option<O>("ORBextractor.descriptor", DARKSLAM_FIELD(descriptor),
                                     std::vector<std::pair<std::string, DescriptorBackend>>{
                                         {"opencv", DescriptorBackend::OpenCV}, {"builtin", DescriptorBackend::Builtin}},
                                     "steered BRIEF: OpenCV's learned pattern or our Gaussian one"));
    return t;
  }();
  return table;
}

OrbExtractorOptions OrbExtractorOptions::from(const io::Settings& settings) {
  OrbExtractorOptions o;
  io::read_options(option_table(), settings, o);
  try {
    o.validate();
  } catch (const Error& e) {
    if (settings.source().empty()) throw;
    fail("{}: {}", settings.source().string(), e.what());  // which file set the bad value
  }
  return o;
}

void OrbExtractorOptions::fit_to_image(cv::Size size, const io::Settings& settings) {
  if (size.width <= 0 || size.height <= 0) fail("ORB extractor: image size {}x{}", size.width, size.height);
  const double area_ratio = static_cast<double>(size.area()) / (640.0 * 480.0);
  if (!settings.has("ORBextractor.nFeatures")) {
    n_features = std::max(300, static_cast<int>(std::lround(1000.0 * area_ratio)));
  }
  if (!settings.has("ORBextractor.nLevels")) {
    const double shorter = std::min(size.width, size.height);
    const int fit = 1 + static_cast<int>(std::floor(std::log(std::max(1.0, shorter / 100.0)) / std::log(scale_factor)));
    n_levels = std::clamp(fit, 1, 8);
  }
  if (!settings.has("ORBextractor.cellSize")) {
    cell_size = std::clamp(static_cast<int>(std::lround(30.0 * std::sqrt(area_ratio))), 15, 45);
  }
  validate();
}

void OrbExtractorOptions::validate() const {
  if (n_features <= 0) fail("ORB extractor: n_features {} (expected a positive count)", n_features);
  if (!(scale_factor > 1.0)) fail("ORB extractor: scale_factor {} (expected a value above 1)", scale_factor);
  if (n_levels < 1 || n_levels > 32) fail("ORB extractor: n_levels {} (expected 1 to 32)", n_levels);
  if (ini_th_fast < 1 || ini_th_fast > 255) fail("ORB extractor: ini_th_fast {} (expected 1 to 255)", ini_th_fast);
  if (min_th_fast < 1 || min_th_fast > ini_th_fast) {
    fail("ORB extractor: min_th_fast {} (expected 1 to ini_th_fast = {})", min_th_fast, ini_th_fast);
  }
  if (cell_size < 8) fail("ORB extractor: cell_size {} (expected at least 8 pixels)", cell_size);
  if (!(quadtree_oversample >= 1.0)) {
    fail("ORB extractor: quadtree_oversample {} (expected at least 1)", quadtree_oversample);
  }
  if (!(adaptive_ratio > 0)) fail("ORB extractor: adaptive_ratio {} (expected a positive factor)", adaptive_ratio);
  if (!(noise_ini_factor > 0) || !(noise_min_factor > 0) || noise_min_factor > noise_ini_factor) {
    fail("ORB extractor: noise factors {} / {} (expected positive, the fallback's at most the first's)",
         noise_ini_factor, noise_min_factor);
  }
  if (!(noise_flat_sigmas >= 0) || !(noise_structured_factor >= 0) || noise_structured_factor > noise_min_factor) {
    fail("ORB extractor: ORBextractor.noiseFlatCellSigmas {} and ORBextractor.noiseFactorStructured {} (expected "
         "at least 0, the structured floor at most noise_min_factor = {}, ORBextractor.noiseFactorMin)",
         noise_flat_sigmas, noise_structured_factor, noise_min_factor);
  }
  if (adaptive_min_th < 1 || adaptive_min_th > min_th_fast) {
    fail("ORB extractor: adaptive_min_th {} (expected 1 to min_th_fast = {})", adaptive_min_th, min_th_fast);
  }
}

std::string OrbExtractorOptions::describe() const {
  std::string adaptive = adaptive_threshold
                             ? fmt::format("adaptive (ratio {}, floor {})", adaptive_ratio, adaptive_min_th)
                             : std::string("fixed");
  if (noise_aware) adaptive += fmt::format(", noise-aware ({} / {} sigma)", noise_ini_factor, noise_min_factor);
  if (noise_aware && noise_flat_sigmas > 0) {
    adaptive += fmt::format(" with the fallback's floor in cells under {} sigma ({} sigma in the others)", noise_flat_sigmas,
                            noise_structured_factor);
  }
  return fmt::format("ORB extractor: {} features, {} levels, scale {}, FAST {} / {} on {} px cells, {} thresholds, "
                     "quadtree oversample {}, levels by {}, {} descriptors",
                     n_features, n_levels, scale_factor, ini_th_fast, min_th_fast, cell_size, adaptive,
                     quadtree_oversample, per_level_by_area ? "area" : "scale", to_string(descriptor));
}

// Everything one pyramid level needs, allocated once per image size.
struct OrbExtractor::Level {
  cv::Mat image;     // level image (level 0: header on the caller's image)
  cv::Mat smoothed;  // Gaussian-smoothed image for the descriptors
  cv::Rect area;     // where keypoints may lie: kOrbEdgeThreshold from every border
  int cols = 0, rows = 0;
  float cell_w = 0, cell_h = 0;
  std::vector<int> cell_ini, cell_min;   // FAST thresholds per cell (row-major)
  std::vector<float> cell_best;          // strongest FAST score per cell
  std::vector<cv::KeyPoint> fast;        // output of one FAST call
  std::vector<cv::KeyPoint> candidates;  // all corners of the level
  std::vector<cv::KeyPoint> keypoints;   // selected, level coordinates
  std::vector<int> selected;
  QuadtreeDistributor quadtree;
  cv::Mat descriptors;
  cv::Ptr<cv::ORB> opencv_orb;

  cv::Rect cell_rect(int c, int r) const {
    const int x0 = area.x + static_cast<int>(std::lround(c * cell_w));
    const int x1 = area.x + static_cast<int>(std::lround((c + 1) * cell_w));
    const int y0 = area.y + static_cast<int>(std::lround(r * cell_h));
    const int y1 = area.y + static_cast<int>(std::lround((r + 1) * cell_h));
    return {x0, y0, x1 - x0, y1 - y0};
  }
};

OrbExtractor::OrbExtractor(const OrbExtractorOptions& options)
    : options_(options), levels_((options.validate(), options.n_levels), options.scale_factor) {
  // Share of n_features per level: geometric with ratio 1/s^2 (area) or 1/s (ORB-SLAM2).
  const int L = options_.n_levels;
  const double ratio = options_.per_level_by_area ? 1.0 / (options_.scale_factor * options_.scale_factor)
                                                  : 1.0 / options_.scale_factor;
  const double first = options_.n_features * (1.0 - ratio) / (1.0 - std::pow(ratio, L));
  targets_.assign(L, 0);
  int assigned = 0;
  for (int l = 0; l < L - 1; ++l) {
    targets_[l] = static_cast<int>(std::lround(first * std::pow(ratio, l)));
    assigned += targets_[l];
  }
  targets_[L - 1] = std::max(0, options_.n_features - assigned);
  work_.resize(L);
  stats_.resize(L);
}

OrbExtractor::~OrbExtractor() = default;

std::vector<int> OrbExtractor::last_level_counts() const {
  std::vector<int> counts;
  counts.reserve(stats_.size());
  for (const auto& s : stats_) counts.push_back(s.kept);
  return counts;
}

const cv::Mat& OrbExtractor::level_image(int level) const {
  if (level < 0 || level >= n_levels()) fail("ORB extractor: no pyramid level {} (have {})", level, n_levels());
  return work_[level].image;
}

void OrbExtractor::prepare(const cv::Size& size) {
  if (size == prepared_size_) return;
  for (int l = 0; l < n_levels(); ++l) {
    Level& lv = work_[l];
    const cv::Size sz(static_cast<int>(std::lround(size.width * levels_.inv_scale[l])),
                      static_cast<int>(std::lround(size.height * levels_.inv_scale[l])));
    if (l > 0) lv.image.create(sz, CV_8UC1);
    lv.smoothed.create(sz, CV_8UC1);
    const int w = std::max(0, sz.width - 2 * kOrbEdgeThreshold);
    const int h = std::max(0, sz.height - 2 * kOrbEdgeThreshold);
    lv.area = cv::Rect(kOrbEdgeThreshold, kOrbEdgeThreshold, w, h);
    lv.cols = std::max(1, static_cast<int>(std::lround(static_cast<double>(w) / options_.cell_size)));
    lv.rows = std::max(1, static_cast<int>(std::lround(static_cast<double>(h) / options_.cell_size)));
    lv.cell_w = static_cast<float>(w) / static_cast<float>(lv.cols);
    lv.cell_h = static_cast<float>(h) / static_cast<float>(lv.rows);
    if (options_.descriptor == DescriptorBackend::OpenCV && !lv.opencv_orb) {
      // One level, our keypoints: only the smoothing and rBRIEF of OpenCV are used.
      lv.opencv_orb = cv::ORB::create(targets_[l] + 1, 1.2f, 1, kOrbEdgeThreshold, 0, 2, cv::ORB::FAST_SCORE,
                                      kOrbPatchSize, options_.ini_th_fast);
    }
  }
  prepared_size_ = size;
}

void OrbExtractor::extract(const cv::Mat& gray, std::vector<cv::KeyPoint>& keypoints, cv::Mat& descriptors) {
  if (gray.empty() || gray.type() != CV_8UC1) {
    fail("ORB extractor: expected an 8-bit single-channel image, got type {} of {}x{}", gray.type(), gray.cols,
         gray.rows);
  }
  prepare(gray.size());
  work_[0].image = gray;
  for (int l = 1; l < n_levels(); ++l) {
    cv::resize(work_[l - 1].image, work_[l].image, work_[l].image.size(), 0, 0, cv::INTER_LINEAR);
  }

  if (options_.parallel && n_levels() > 1) {
    cv::parallel_for_(cv::Range(0, n_levels()), [this](const cv::Range& range) {
      for (int l = range.start; l < range.end; ++l) process_level(l);
    }, n_levels());
  } else {
    for (int l = 0; l < n_levels(); ++l) process_level(l);
  }

  int total = 0;
  for (const Level& lv : work_) total += static_cast<int>(lv.keypoints.size());
  keypoints.clear();
  keypoints.reserve(total);
  // A fresh matrix every call: callers keep earlier descriptors (FrameFeatures shares the data).
  descriptors.release();
  descriptors.create(total, kOrbDescriptorBytes, CV_8U);
  int row = 0;
  for (int l = 0; l < n_levels(); ++l) {
    const Level& lv = work_[l];
    const float s = levels_.scale[l];
    // cv::resize aligns pixel centres: level pixel x covers level-0 (x + 0.5) * r - 0.5, where
    // r is the ratio of the actual image sizes (sizes are rounded, so r differs from s and per
    // axis). ORB-SLAM2's pt * s puts coarse-level keypoints up to ~1.4 px up and left of the
    // corner (test CoarseLevelPositionsAreUnbiased).
    const float rx = static_cast<float>(gray.cols) / static_cast<float>(lv.smoothed.cols);
    const float ry = static_cast<float>(gray.rows) / static_cast<float>(lv.smoothed.rows);
    for (const cv::KeyPoint& kp : lv.keypoints) {
      const cv::Point2f pt0 = l == 0 ? kp.pt : cv::Point2f((kp.pt.x + 0.5f) * rx - 0.5f, (kp.pt.y + 0.5f) * ry - 0.5f);
      keypoints.emplace_back(pt0, kOrbPatchSize * s, kp.angle, kp.response, l);
    }
    if (!lv.keypoints.empty()) {
      lv.descriptors.copyTo(descriptors.rowRange(row, row + static_cast<int>(lv.keypoints.size())));
    }
    row += static_cast<int>(lv.keypoints.size());
  }
}

void OrbExtractor::process_level(int level) {
  Level& lv = work_[level];
  OrbLevelStats& st = stats_[level];
  st = OrbLevelStats{};
  st.size = lv.image.size();
  st.target = targets_[level];
  st.cells = lv.cols * lv.rows;
  lv.candidates.clear();
  lv.keypoints.clear();
  if (lv.area.width <= 0 || lv.area.height <= 0 || st.target == 0) {
    lv.descriptors.create(0, kOrbDescriptorBytes, CV_8U);
    return;
  }

  // Thresholds per cell: ORB-SLAM2's pair, or lowered with the cell's contrast.
  const int ini = options_.ini_th_fast, min = options_.min_th_fast;
  const size_t n_cells = static_cast<size_t>(lv.cols) * lv.rows;
  lv.cell_ini.assign(n_cells, ini);
  lv.cell_min.assign(n_cells, min);
  if (options_.adaptive_threshold) {
    for (int r = 0; r < lv.rows; ++r) {
      for (int c = 0; c < lv.cols; ++c) {
        const size_t k = static_cast<size_t>(r) * lv.cols + c;
        const double s = intensity_std(lv.image, lv.cell_rect(c, r));
        lv.cell_ini[k] = std::clamp(static_cast<int>(std::lround(options_.adaptive_ratio * s)), options_.adaptive_min_th, ini);
        lv.cell_min[k] = std::clamp(static_cast<int>(std::lround(static_cast<double>(lv.cell_ini[k]) * min / ini)),
                                    options_.adaptive_min_th, lv.cell_ini[k]);
      }
    }
  }
  if (options_.noise_aware) {
    st.noise_sigma = level_noise_sigma(lv.image);
    const int floor_ini = std::min(255, static_cast<int>(std::ceil(options_.noise_ini_factor * st.noise_sigma)));
    const int floor_min = std::min(255, static_cast<int>(std::ceil(options_.noise_min_factor * st.noise_sigma)));
    // The fallback floor where noise alone explains a cell's deviation; where the cell has
    // structure, a lower one, so that its weak real corners still count when nothing in it
    // reaches the first threshold.
    const double flat_std = options_.noise_flat_sigmas * st.noise_sigma;
    const int floor_structured = std::min(255, static_cast<int>(std::ceil(options_.noise_structured_factor * st.noise_sigma)));
    for (int r = 0; r < lv.rows; ++r) {
      for (int c = 0; c < lv.cols; ++c) {
        const size_t k = static_cast<size_t>(r) * lv.cols + c;
        lv.cell_ini[k] = std::max(lv.cell_ini[k], floor_ini);
        if (floor_min > lv.cell_min[k]) {
          const bool flat = flat_std <= 0 || intensity_std(lv.image, lv.cell_rect(c, r)) < flat_std;
          lv.cell_min[k] = flat ? floor_min : std::max(lv.cell_min[k], floor_structured);
        }
        lv.cell_min[k] = std::min(lv.cell_ini[k], lv.cell_min[k]);
      }
    }
  }
  const int lowest = *std::min_element(lv.cell_min.begin(), lv.cell_min.end());

  // FAST scores do not depend on the detection threshold, so "FAST at t" is exactly "score >= t"
  // of a pass at any lower threshold. Pass 1 runs over the whole level at the lowest first
  // threshold; each cell keeps its corners at or above its own first threshold. Pass 2 runs the
  // fallback threshold only over runs of cells that kept nothing (ORB-SLAM2's per-cell retry,
  // with few FAST calls and non-maximum suppression that sees across cell borders).
  auto cell_of = [&](const cv::KeyPoint& kp) {
    const int c = std::clamp(static_cast<int>((kp.pt.x - lv.area.x) / lv.cell_w), 0, lv.cols - 1);
    const int r = std::clamp(static_cast<int>((kp.pt.y - lv.area.y) / lv.cell_h), 0, lv.rows - 1);
    return r * lv.cols + c;
  };
  // FAST on `rect` (level coordinates) at threshold th into lv.fast, in level coordinates.
  auto fast_on = [&](cv::Rect rect, int th) {
    rect &= cv::Rect(0, 0, lv.image.cols, lv.image.rows);
    lv.fast.clear();
    cv::FAST(lv.image(rect), lv.fast, th, true, cv::FastFeatureDetector::TYPE_9_16);
    for (cv::KeyPoint& kp : lv.fast) {
      kp.pt.x += static_cast<float>(rect.x);
      kp.pt.y += static_cast<float>(rect.y);
    }
  };
  const int first = *std::min_element(lv.cell_ini.begin(), lv.cell_ini.end());
  fast_on(cv::Rect(lv.area.x - kFastRadius, lv.area.y - kFastRadius, lv.area.width + 2 * kFastRadius,
                   lv.area.height + 2 * kFastRadius),
          first);
  lv.cell_best.assign(n_cells, 0.0f);
  for (const cv::KeyPoint& kp : lv.fast) {
    const int k = cell_of(kp);
    lv.cell_best[k] = std::max(lv.cell_best[k], kp.response);
  }
  const bool pass1_has_all = first <= lowest;  // pass 1 already ran at every fallback threshold
  for (const cv::KeyPoint& kp : lv.fast) {
    const int k = cell_of(kp);
    const bool fallback = lv.cell_best[k] < static_cast<float>(lv.cell_ini[k]);
    if (kp.response >= static_cast<float>(fallback ? lv.cell_min[k] : lv.cell_ini[k])) {
      if (!fallback || pass1_has_all) lv.candidates.push_back(kp);
    }
  }
  if (!pass1_has_all) {
    // Pad by one pixel more than FAST's border so that non-maximum suppression inside the run
    // compares with scored neighbours, exactly as a pass over the whole level would.
    constexpr int kPad = kFastRadius + 2;
    for (int r = 0; r < lv.rows; ++r) {
      for (int c = 0; c < lv.cols;) {
        const auto is_fallback = [&](int col) {
          const size_t k = static_cast<size_t>(r) * lv.cols + col;
          return lv.cell_best[k] < static_cast<float>(lv.cell_ini[k]);
        };
        if (!is_fallback(c)) {
          ++c;
          continue;
        }
        int end = c;
        int run_min = 255;
        while (end < lv.cols && is_fallback(end)) {
          run_min = std::min(run_min, lv.cell_min[static_cast<size_t>(r) * lv.cols + end]);
          ++end;
        }
        const cv::Rect first_cell = lv.cell_rect(c, r), last_cell = lv.cell_rect(end - 1, r);
        fast_on(cv::Rect(first_cell.x - kPad, first_cell.y - kPad, last_cell.br().x - first_cell.x + 2 * kPad,
                         first_cell.height + 2 * kPad),
                run_min);
        for (const cv::KeyPoint& kp : lv.fast) {
          if (!lv.area.contains(cv::Point(cvRound(kp.pt.x), cvRound(kp.pt.y)))) continue;
          const int k = cell_of(kp);
          if (k / lv.cols != r || k % lv.cols < c || k % lv.cols >= end) continue;  // another row or run
          if (kp.response >= static_cast<float>(lv.cell_min[k])) {
            lv.candidates.push_back(kp);
            lv.cell_best[k] = std::max(lv.cell_best[k], kp.response);
          }
        }
        c = end;
      }
    }
  }
  double ini_sum = 0;
  for (size_t k = 0; k < n_cells; ++k) {
    ini_sum += lv.cell_ini[k];
    if (lv.cell_best[k] < static_cast<float>(lv.cell_ini[k])) ++st.cells_fallback;
    if (lv.cell_best[k] < static_cast<float>(lv.cell_min[k])) ++st.cells_empty;
  }
  st.mean_ini_threshold = ini_sum / std::max(1, st.cells);
  st.candidates = static_cast<int>(lv.candidates.size());

  // Spread over the level, strongest per quadtree node.
  lv.quadtree.distribute(lv.candidates, cv::Rect2f(lv.area), st.target, lv.selected,
                         static_cast<int>(std::lround(options_.quadtree_oversample * st.target)));
  lv.keypoints.reserve(lv.selected.size());
  for (int i : lv.selected) {
    cv::KeyPoint kp = lv.candidates[i];
    kp.octave = level;
    kp.angle = intensity_centroid_angle(lv.image, cv::Point(cvRound(kp.pt.x), cvRound(kp.pt.y)));
    lv.keypoints.push_back(kp);
  }
  st.kept = static_cast<int>(lv.keypoints.size());

  if (options_.descriptor == DescriptorBackend::OpenCV) {
    std::vector<cv::KeyPoint> kps = lv.keypoints;
    for (cv::KeyPoint& kp : kps) kp.octave = 0;
    lv.opencv_orb->compute(lv.image, kps, lv.descriptors);
    if (kps.size() != lv.keypoints.size()) {
      fail("ORB extractor: OpenCV dropped {} of {} keypoints at level {}", lv.keypoints.size() - kps.size(),
           lv.keypoints.size(), level);
    }
  } else {
    cv::GaussianBlur(lv.image, lv.smoothed, cv::Size(7, 7), 2, 2, cv::BORDER_REFLECT_101);
    lv.descriptors.create(static_cast<int>(lv.keypoints.size()), kOrbDescriptorBytes, CV_8U);
    steered_brief(lv.smoothed, lv.keypoints, lv.descriptors);
  }
}

}  // namespace darkslam::feature
