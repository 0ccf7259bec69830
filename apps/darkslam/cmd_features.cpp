// darkslam features: the ORB front end against OpenCV's ORB on a sequence. For each extractor,
// the time per frame and the mean number of matches between consecutive frames (frame i and
// i + step) that survive a fundamental-matrix RANSAC (1 px, confidence 0.99), both sides matched
// by the same brute-force Hamming matcher, and how evenly the keypoints cover the image.
#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <memory>
#include <optional>

#include <opencv2/calib3d.hpp>
#include <opencv2/features2d.hpp>

#include "command.h"
#include "common/error.h"
#include "common/progress.h"
#include "common/stats.h"
#include "common/timer.h"
#include "enhance/enhancer.h"
#include "feature/matcher.h"
#include "feature/orb_extractor.h"
#include "geometry/camera.h"
#include "io/atomic_file.h"
#include "io/dataset.h"
#include "io/settings.h"

namespace darkslam::app {
namespace {

struct Args {
  std::string dataset;
  std::string config;
  int features = 1000;
  int step = 1;
  size_t max_frames = 0;
  bool adaptive = false;
  std::string descriptor;  // empty: the settings' (default builtin)
  double oversample = 0;   // 0: the settings'
  std::string levels_by;   // empty: the settings'
  double ratio = 1.0;
  bool cross_check = true;
  std::string enhancer = "none";
  std::string models;
  std::string json;
  bool quiet = false;
};

// Features of one frame as both extractors give them.
struct Extracted {
  std::vector<cv::KeyPoint> keypoints;
  cv::Mat descriptors;
  std::vector<cv::Point2f> points;  // undistorted where the camera is known
};

class Side {
 public:
  virtual ~Side() = default;
  virtual std::string name() const = 0;
  virtual void extract(const cv::Mat& gray, Extracted& out) = 0;
};

class OursSide : public Side {
 public:
  explicit OursSide(const feature::OrbExtractorOptions& o) : extractor_(o) {}
  std::string name() const override { return "darkslam ORB"; }
  void extract(const cv::Mat& gray, Extracted& out) override { extractor_.extract(gray, out.keypoints, out.descriptors); }

 private:
  feature::OrbExtractor extractor_;
};

class OpenCVSide : public Side {
 public:
  explicit OpenCVSide(const feature::OrbExtractorOptions& o)
      : orb_(cv::ORB::create(o.n_features, static_cast<float>(o.scale_factor), o.n_levels, 31, 0, 2,
                             cv::ORB::HARRIS_SCORE, 31, o.ini_th_fast)) {}
  std::string name() const override { return "OpenCV ORB"; }
  void extract(const cv::Mat& gray, Extracted& out) override {
    orb_->detectAndCompute(gray, cv::noArray(), out.keypoints, out.descriptors);
  }

 private:
  cv::Ptr<cv::ORB> orb_;
};

struct SideResult {
  std::vector<double> extract_ms, features, matches, inliers, coverage;
};

// Spread of the keypoints: the fraction of the cells of a 16 x 12 grid over the image that hold
// at least one keypoint.
double coverage(const std::vector<cv::KeyPoint>& keypoints, cv::Size size) {
  constexpr int kCols = 16, kRows = 12;
  std::vector<uint8_t> hit(kCols * kRows, 0);
  for (const auto& kp : keypoints) {
    const int c = std::clamp(static_cast<int>(kp.pt.x * kCols / size.width), 0, kCols - 1);
    const int r = std::clamp(static_cast<int>(kp.pt.y * kRows / size.height), 0, kRows - 1);
    hit[static_cast<size_t>(r * kCols + c)] = 1;
  }
  return static_cast<double>(std::count(hit.begin(), hit.end(), 1)) / (kCols * kRows);
}

int inliers_between(const Extracted& a, const Extracted& b, const Args& args, double& matches_out) {
  const auto matches = feature::match_brute_force(a.descriptors, b.descriptors, args.ratio, args.cross_check);
  matches_out = static_cast<double>(matches.size());
  if (matches.size() < 8) return 0;
  std::vector<cv::Point2f> p1, p2;
  for (const auto& m : matches) {
    p1.push_back(a.points[static_cast<size_t>(m.i1)]);
    p2.push_back(b.points[static_cast<size_t>(m.i2)]);
  }
  std::vector<uchar> mask;
  const cv::Mat F = cv::findFundamentalMat(p1, p2, cv::FM_RANSAC, 1.0, 0.99, mask);
  if (F.empty()) return 0;
  return cv::countNonZero(mask);
}

int run(const Args& args) {
  if (args.step < 1) fail("--step {} (expected at least 1)", args.step);
  if (args.features < 1) fail("--features {} (expected a positive count)", args.features);
  io::DatasetOptions dopt;
  dopt.color = io::ColorMode::Gray;
  auto dataset = io::open_dataset(args.dataset, dopt);

  feature::OrbExtractorOptions o;
  std::optional<io::CameraParams> camera_params = dataset->camera();
  if (!args.config.empty()) {
    const io::Settings settings = io::Settings::load(args.config);
    o = feature::OrbExtractorOptions::from(settings);
    if (auto c = settings.camera()) camera_params = c;
  }
  o.n_features = args.features;
  if (args.adaptive) o.adaptive_threshold = true;
  if (args.descriptor == "opencv") {
    o.descriptor = feature::DescriptorBackend::OpenCV;
  } else if (args.descriptor == "builtin") {
    o.descriptor = feature::DescriptorBackend::Builtin;
  } else if (!args.descriptor.empty()) {
    fail("--descriptor {} (expected builtin or opencv)", args.descriptor);
  }
  if (args.oversample != 0) o.quadtree_oversample = args.oversample;
  if (args.levels_by == "area") {
    o.per_level_by_area = true;
  } else if (args.levels_by == "scale") {
    o.per_level_by_area = false;
  } else if (!args.levels_by.empty()) {
    fail("--levels-by {} (expected area or scale)", args.levels_by);
  }
  o.validate();

  std::vector<std::unique_ptr<Side>> sides;
  sides.push_back(std::make_unique<OursSide>(o));
  sides.push_back(std::make_unique<OpenCVSide>(o));
  std::vector<SideResult> results(sides.size());
  std::vector<std::vector<Extracted>> history(sides.size());  // the last `step` frames per side

  enhance::EnhancerOptions eopt;
  eopt.models_dir = args.models;
  auto enhancer = enhance::make_enhancer(args.enhancer, eopt);
  enhance::EnhanceOutput enhanced;

  std::optional<geometry::PinholeCamera> camera;
  cv::setRNGSeed(20240601);  // RANSAC sampling
  const size_t total = args.max_frames > 0 ? std::min(args.max_frames, dataset->size()) : dataset->size();
  Progress progress("features", total, !args.quiet);
  size_t n = 0;
  while (auto frame = dataset->next()) {
    if (args.max_frames > 0 && n >= args.max_frames) break;
    if (!camera && camera_params) {
      io::CameraParams c = *camera_params;
      if (c.width == 0) c.width = frame->image.cols, c.height = frame->image.rows;
      camera.emplace(c);
    }
    enhancer->apply_at(frame->image, frame->t_ns, enhanced);
    for (size_t s = 0; s < sides.size(); ++s) {
      Extracted e;
      Stopwatch sw;
      sides[s]->extract(enhanced.gray, e);
      results[s].extract_ms.push_back(sw.elapsed_ms());
      results[s].features.push_back(static_cast<double>(e.keypoints.size()));
      results[s].coverage.push_back(coverage(e.keypoints, frame->image.size()));
      e.points.reserve(e.keypoints.size());
      for (const auto& kp : e.keypoints) {
        if (camera && camera->has_distortion()) {
          const Vec2 u = camera->undistort_pixel(Vec2(kp.pt.x, kp.pt.y));
          e.points.emplace_back(static_cast<float>(u.x()), static_cast<float>(u.y()));
        } else {
          e.points.push_back(kp.pt);
        }
      }
      auto& h = history[s];
      if (h.size() == static_cast<size_t>(args.step)) {
        double matches = 0;
        results[s].inliers.push_back(inliers_between(h.front(), e, args, matches));
        results[s].matches.push_back(matches);
        h.erase(h.begin());
      }
      h.push_back(std::move(e));
    }
    progress.update(++n);
  }
  progress.finish();
  if (n < static_cast<size_t>(args.step) + 1) fail("{}: {} frames, too few for step {}", args.dataset, n, args.step);

  fmt::print("{}\n", o.describe());
  fmt::print("dataset {} | enhancer {} | {} frames, pairs (i, i+{}) | points {} | matcher: brute force, cross-check "
             "{}, ratio {}\n",
             dataset->name(), enhancer->spec(), n, args.step, camera && camera->has_distortion() ? "undistorted" : "as detected",
             args.cross_check ? "on" : "off", args.ratio < 1.0 ? fmt::format("{}", args.ratio) : std::string("off"));
  fmt::print("{:<14} {:>9} {:>9} {:>13} {:>15} {:>9} {:>15} {:>11}\n", "extractor", "features", "matches",
             "inliers mean", "inliers median", "coverage", "extract ms med", "ms mean");
  nlohmann::json out;
  out["dataset"] = args.dataset;
  out["frames"] = n;
  out["step"] = args.step;
  out["enhancer"] = enhancer->spec();
  out["extractor_options"] = o.describe();
  for (size_t s = 0; s < sides.size(); ++s) {
    const Summary t = summarize(results[s].extract_ms), f = summarize(results[s].features),
                  m = summarize(results[s].matches), in = summarize(results[s].inliers),
                  cov = summarize(results[s].coverage);
    fmt::print("{:<14} {:>9.1f} {:>9.1f} {:>13.1f} {:>15.1f} {:>9.2f} {:>15.2f} {:>11.2f}\n", sides[s]->name(), f.mean,
               m.mean, in.mean, in.median, cov.mean, t.median, t.mean);
    out["extractors"].push_back({{"name", sides[s]->name()},
                                 {"features_mean", f.mean},
                                 {"matches_mean", m.mean},
                                 {"inliers_mean", in.mean},
                                 {"inliers_median", in.median},
                                 {"coverage_mean", cov.mean},
                                 {"extract_ms_median", t.median},
                                 {"extract_ms_mean", t.mean}});
  }
  if (!args.json.empty()) io::write_text_atomic(args.json, out.dump(2) + "\n");
  return 0;
}

RunFn setup(CLI::App& sub) {
  auto args = std::make_shared<Args>();
  sub.add_option("--dataset", args->dataset, "Image sequence: tum:PATH, euroc:PATH, folder:PATH, ... (see README)")
      ->required();
  sub.add_option("--config", args->config,
                 "Settings YAML: ORBextractor.* keys (incl. adaptiveThreshold, adaptiveRatio, adaptiveMinThFAST) and "
                 "Camera.* (for undistortion; default: the dataset's own camera.yaml)");
  sub.add_option("--features", args->features, "Features per frame for both extractors")->capture_default_str();
  sub.add_option("--step", args->step, "Match frame i with frame i + step")->capture_default_str();
  sub.add_option("--max-frames", args->max_frames, "Use only the first N frames (0: all)")->capture_default_str();
  sub.add_flag("--adaptive", args->adaptive, "Contrast-adaptive FAST thresholds in our extractor");
  sub.add_option("--descriptor", args->descriptor,
                 "Descriptor of our extractor: builtin (own steered BRIEF) or opencv (cv::ORB::compute); "
                 "default: ORBextractor.descriptor of --config, else the extractor's default");
  sub.add_option("--oversample", args->oversample,
                 "Quadtree nodes per feature (1: ORB-SLAM2's spread; larger: stronger corners); default: "
                 "ORBextractor.quadtreeOversample of --config, else the extractor's default");
  sub.add_option("--levels-by", args->levels_by,
                 "Features per pyramid level proportional to level area or to 1/scale (ORB-SLAM2); default: "
                 "ORBextractor.levelsByArea of --config, else the extractor's default");
  sub.add_option("--ratio", args->ratio, "Nearest/second-nearest ratio test of the matcher (1: off)")
      ->capture_default_str();
  sub.add_flag("!--no-cross-check", args->cross_check, "Do not require mutual nearest neighbours");
  sub.add_option("--enhancer", args->enhancer,
                 "Enhancer applied to every frame before both extractors (spec as for darkslam enhance)")
      ->capture_default_str();
  sub.add_option("--models", args->models, "Folder of the learned enhancers' weights (default: ../shared/models)");
  sub.add_option("--json", args->json, "Also write the figures to this JSON file");
  sub.add_flag("-q,--quiet", args->quiet, "No progress line");
  return [args] { return run(*args); };
}

Registration reg{"features", "Compare our ORB extractor with OpenCV's: time and RANSAC-inlier matches", setup};

}  // namespace
}  // namespace darkslam::app
