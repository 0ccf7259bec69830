// ORB extractor in the manner of ORB-SLAM2 (Mur-Artal & Tardós 2017; Rublee et al. 2011),
// written anew, with an optional contrast-adaptive FAST threshold for (enhanced) dark images.
//
// Per level of a scale pyramid (factor 1.2, 8 levels by default):
//   1. FAST-9 on cells of ~30 px with threshold ini_th_fast; a cell that finds nothing is
//      searched again with min_th_fast. With adaptive_threshold, both thresholds are lowered per
//      cell in proportion to the cell's intensity standard deviation (see OrbExtractorOptions).
//   2. A quadtree splits the level until it holds as many non-empty nodes as the level's share
//      of n_features, and keeps the strongest corner (FAST score) of each node.
//   3. Orientation by the intensity centroid of a disc of radius 15 (Rublee et al., Sec. 3.2).
//   4. 256-bit steered BRIEF on the level smoothed by a 7x7 Gaussian (sigma 2): OpenCV's
//      rBRIEF (cv::ORB::compute on the level with our keypoints and angles), or our own.
// Keypoints keep at least 19 px (at their level) from the image border, so every sample of the
// rotated 31x31 patch lies inside the image.
#pragma once

#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "feature/scale_levels.h"
#include "io/option_table.h"
#include "io/settings.h"

namespace darkslam::feature {

enum class DescriptorBackend {
  Builtin,  // our steered BRIEF on the smoothed pyramid we already hold (pattern: brief_pattern.h)
  OpenCV    // cv::ORB::compute per level with our keypoints (OpenCV's learned rBRIEF pattern)
};
std::string to_string(DescriptorBackend backend);

struct OrbExtractorOptions {
  int n_features = 1000;      // ORBextractor.nFeatures: total over all levels
  double scale_factor = 1.2;  // ORBextractor.scaleFactor
  int n_levels = 8;           // ORBextractor.nLevels
  int ini_th_fast = 20;       // ORBextractor.iniThFAST: first FAST threshold of a cell
  int min_th_fast = 7;        // ORBextractor.minThFAST: fallback where a cell finds nothing
  int cell_size = 30;         // side of a FAST cell at every level, pixels

  // Contrast-adaptive thresholds (ORBextractor.adaptiveThreshold, .adaptiveRatio,
  // .adaptiveMinThFAST). Per cell with intensity standard deviation s:
  //   ini = clamp(round(adaptive_ratio * s), adaptive_min_th, ini_th_fast)
  //   min = clamp(round(ini * min_th_fast / ini_th_fast), adaptive_min_th, ini)
  // Well-textured cells keep ORB-SLAM2's thresholds; flat or dark cells get lower ones, so an
  // enhanced dark image (low contrast, amplified noise) still yields corners where it has any
  // structure, without flooding bright cells with noise corners.
  bool adaptive_threshold = false;
  double adaptive_ratio = 0.5;
  int adaptive_min_th = 3;

  // Noise-aware thresholds (ORBextractor.noiseAware, .noiseFactorIni, .noiseFactorMin). The
  // noise sigma of each level is measured on the level itself (level_noise_sigma below), and
  // no cell's thresholds go under noise_ini_factor * sigma (first) and noise_min_factor * sigma
  // (fallback), over ini_th_fast and min_th_fast if need be. FAST compares a pixel with a ring
  // of radius 3; for Gaussian noise the factors give few corners on noise alone (see
  // docs/benchmarks.md, "Noise-aware FAST thresholds"), whatever the gain applied before.
  bool noise_aware = false;
  double noise_ini_factor = 4.0;
  double noise_min_factor = 3.5;
  // With noise_flat_sigmas > 0 (ORBextractor.noiseFlatCellSigmas; 0: every cell) the fallback
  // floor of noise_min_factor * sigma applies only to cells whose intensity deviation is under
  // noise_flat_sigmas * sigma (cells that noise alone explains); a cell with structure has its
  // fallback floor at noise_structured_factor * sigma (ORBextractor.noiseFactorStructured).
  double noise_flat_sigmas = 0.0;
  double noise_structured_factor = 0.0;

  // Quadtree nodes per level as a multiple of the level's feature count; the strongest node
  // winners are kept. 1 is ORB-SLAM2 (one feature per node, the most even spread); larger
  // values keep stronger, more repeatable corners at the cost of spread (see docs/benchmarks.md).
  double quadtree_oversample = 1.0;
  // Features per level: true gives each level a share proportional to its area (uniform
  // density in level pixels, as the issue asks); false uses ORB-SLAM2's and OpenCV's share
  // proportional to 1/scale.
  bool per_level_by_area = true;
  // OpenCV's learned pattern gives ~8% more RANSAC inliers on tum_fr1_rpy than our Gaussian
  // pattern (docs/benchmarks.md), so it is the default (ORBextractor.descriptor).
  DescriptorBackend descriptor = DescriptorBackend::OpenCV;
  bool parallel = true;  // levels processed concurrently with cv::parallel_for_

  // The ORBextractor.* keys (ORB-SLAM2's and ours): key, field, range, doc.
  static const io::OptionTable<OrbExtractorOptions>& option_table();
  // The defaults above with every ORBextractor.* key the settings set; Error (naming the file,
  // line and key) for a value out of range.
  static OrbExtractorOptions from(const io::Settings& settings);
  // The feature count, pyramid levels and FAST cell size for images of `size`, each only where
  // `settings` does not set it (ORBextractor.nFeatures, .nLevels, .cellSize). ORB-SLAM2's values
  // (1000, 8, 30 px) are for 640x480; elsewhere the features keep their density per pixel
  // (at least 300: initialization needs matches), the coarsest level keeps a shorter side of
  // at least 100 px (a 19 px border on each side leaves room for corners) and the cells keep
  // their share of the image (30 px * sqrt(area ratio), 15 to 45 px).
  void fit_to_image(cv::Size size, const io::Settings& settings);
  // Throws darkslam::Error naming the bad field.
  void validate() const;
  // One line for the start-up echo of a run's configuration.
  std::string describe() const;
};

// What one level did in the last extract() call (diagnostics, tests, logs).
struct OrbLevelStats {
  cv::Size size;            // level image size
  int target = 0;           // share of n_features
  int cells = 0;            // FAST cells
  int cells_fallback = 0;   // cells where the first threshold found nothing and the fallback ran
  int cells_empty = 0;      // cells with no corner even at the fallback threshold
  int candidates = 0;       // corners found before the quadtree
  int kept = 0;             // keypoints returned for this level
  double mean_ini_threshold = 0;  // mean first threshold over cells (differs from ini_th_fast
                                  // only with adaptive or noise-aware thresholds)
  double noise_sigma = 0;         // measured noise of the level (noise_aware only; 0 otherwise)
};

// Noise standard deviation of an 8-bit image as FAST sees it: the median absolute value of
// r = I(x-3,y) + I(x+3,y) + I(x,y-3) + I(x,y+3) - 4 I(x,y) (a Laplacian at FAST's radius, which
// cancels smooth shading; var r = 20 sigma^2 for white noise, and for noise correlated over
// less than 3 pixels, as after a small smoothing filter) times 1.4826 / sqrt(20). The median
// keeps texture and edges, a minority of pixels in most images, from inflating it. Every
// `step`-th row and column is sampled.
double level_noise_sigma(const cv::Mat& gray, int step = 2);

class OrbExtractor {
 public:
  // Throws darkslam::Error for invalid options.
  explicit OrbExtractor(const OrbExtractorOptions& options = {});
  ~OrbExtractor();
  OrbExtractor(const OrbExtractor&) = delete;
  OrbExtractor& operator=(const OrbExtractor&) = delete;

  // Extracts up to n_features keypoints from an 8-bit gray image (CV_8UC1).
  // keypoints: level-0 pixel coordinates of the input (distorted) image, grouped by level in
  // increasing order; octave = level, angle in degrees [0, 360), response = FAST score,
  // size = 31 * scale(level). descriptors: N x 32 CV_8U, row i belongs to keypoints[i].
  // Internal buffers are allocated on the first call for a given image size and reused;
  // `descriptors` gets new storage on every call, so matrices of earlier calls that share data
  // with it (e.g. held by FrameFeatures) stay valid. Not thread-safe: one extractor per thread.
  void extract(const cv::Mat& gray, std::vector<cv::KeyPoint>& keypoints, cv::Mat& descriptors);

  const OrbExtractorOptions& options() const { return options_; }
  const ScaleLevels& levels() const { return levels_; }
  int n_levels() const { return levels_.n_levels; }
  double scale_factor() const { return levels_.scale_factor; }
  const std::vector<float>& scale_factors() const { return levels_.scale; }
  const std::vector<float>& inv_scale_factors() const { return levels_.inv_scale; }
  const std::vector<float>& level_sigma2() const { return levels_.sigma2; }
  const std::vector<float>& inv_level_sigma2() const { return levels_.inv_sigma2; }
  // Features each level aims for (sums to n_features).
  const std::vector<int>& level_targets() const { return targets_; }

  // Per-level diagnostics of the last extract() call.
  const std::vector<OrbLevelStats>& last_level_stats() const { return stats_; }
  std::vector<int> last_level_counts() const;
  // Pyramid level l of the last call (level 0 is the input itself).
  const cv::Mat& level_image(int level) const;

 private:
  struct Level;
  void prepare(const cv::Size& size);
  void process_level(int level);

  OrbExtractorOptions options_;
  ScaleLevels levels_;
  std::vector<int> targets_;
  std::vector<Level> work_;
  std::vector<OrbLevelStats> stats_;
  cv::Size prepared_size_;
};

}  // namespace darkslam::feature
