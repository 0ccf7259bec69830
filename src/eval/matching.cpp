#include "eval/matching.h"

#include <fmt/format.h>

#include <algorithm>
#include <map>
#include <numeric>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/features2d.hpp>

#include "common/error.h"
#include "common/progress.h"

namespace darkslam::eval {

namespace {

class OpenCvOrb : public FeatureExtractor {
 public:
  explicit OpenCvOrb(int n_features)
      : n_features_(n_features), orb_(cv::ORB::create(n_features, 1.2f, 8, 31, 0, 2, cv::ORB::HARRIS_SCORE, 31, 20)) {}
  std::string name() const override {
    return fmt::format("opencv-orb(n={}, levels=8, scale=1.2, fast=20)", n_features_);
  }
  void extract(const cv::Mat& gray, std::vector<cv::KeyPoint>& keypoints, cv::Mat& descriptors) override {
    orb_->detectAndCompute(gray, cv::noArray(), keypoints, descriptors);
  }

 private:
  int n_features_;
  cv::Ptr<cv::ORB> orb_;
};

class DarkslamOrb : public FeatureExtractor {
 public:
  explicit DarkslamOrb(const feature::OrbExtractorOptions& options) : extractor_(options) {}
  std::string name() const override { return fmt::format("darkslam-orb ({})", extractor_.options().describe()); }
  void extract(const cv::Mat& gray, std::vector<cv::KeyPoint>& keypoints, cv::Mat& descriptors) override {
    extractor_.extract(gray, keypoints, descriptors);
  }

 private:
  feature::OrbExtractor extractor_;
};

double mean_of(const std::vector<PairMatches>& pairs, size_t PairMatches::*field) {
  if (pairs.empty()) return 0.0;
  double sum = 0.0;
  for (const auto& p : pairs) sum += static_cast<double>(p.*field);
  return sum / static_cast<double>(pairs.size());
}

}  // namespace

std::unique_ptr<FeatureExtractor> make_opencv_orb(int n_features) { return std::make_unique<OpenCvOrb>(n_features); }

std::unique_ptr<FeatureExtractor> make_darkslam_orb(const feature::OrbExtractorOptions& options) {
  return std::make_unique<DarkslamOrb>(options);
}

std::unique_ptr<FeatureExtractor> make_extractor(const std::string& name, int n_features) {
  if (n_features < 1) fail("extractor: the number of features must be positive, got {}", n_features);
  if (name == "opencv") return make_opencv_orb(n_features);
  if (name == "darkslam") {
    feature::OrbExtractorOptions options;
    options.n_features = n_features;
    return make_darkslam_orb(options);
  }
  fail("unknown extractor '{}' (expected darkslam or opencv)", name);
}

double MatchingResult::mean_inliers() const { return mean_of(pairs, &PairMatches::inliers); }
double MatchingResult::mean_matches() const { return mean_of(pairs, &PairMatches::matches); }
double MatchingResult::mean_keypoints() const {
  if (pairs.empty()) return 0.0;
  double sum = 0.0;
  for (const auto& p : pairs) sum += 0.5 * static_cast<double>(p.keypoints_a + p.keypoints_b);
  return sum / static_cast<double>(pairs.size());
}

PairMatches match_pair(const std::vector<cv::KeyPoint>& keypoints_a, const cv::Mat& descriptors_a,
                       const std::vector<cv::KeyPoint>& keypoints_b, const cv::Mat& descriptors_b,
                       const MatchingOptions& options) {
  PairMatches r;
  r.keypoints_a = keypoints_a.size();
  r.keypoints_b = keypoints_b.size();
  if (descriptors_a.empty() || descriptors_b.empty()) return r;
  cv::BFMatcher matcher(cv::NORM_HAMMING, /*crossCheck=*/true);
  std::vector<cv::DMatch> matches;
  matcher.match(descriptors_a, descriptors_b, matches);
  r.matches = matches.size();
  if (matches.size() < 8) return r;  // the 8-point minimum of the F fit
  std::vector<cv::Point2f> pa, pb;
  pa.reserve(matches.size());
  pb.reserve(matches.size());
  for (const auto& m : matches) {
    pa.push_back(keypoints_a[static_cast<size_t>(m.queryIdx)].pt);
    pb.push_back(keypoints_b[static_cast<size_t>(m.trainIdx)].pt);
  }
  cv::setRNGSeed(static_cast<int>(options.seed));
  std::vector<uchar> inlier_mask;
  const cv::Mat F = cv::findFundamentalMat(pa, pb, cv::FM_RANSAC, options.ransac_threshold_px,
                                           options.ransac_confidence, inlier_mask);
  if (F.empty() || inlier_mask.size() != matches.size()) return r;
  r.inliers = static_cast<size_t>(std::count(inlier_mask.begin(), inlier_mask.end(), uchar{1}));
  return r;
}

MatchingResult run_matching(io::Dataset& dataset, enhance::Enhancer& enhancer, FeatureExtractor& extractor,
                            const MatchingOptions& options) {
  if (options.step == 0) fail("matches: --step must be at least 1");
  MatchingResult result;
  result.sequence = dataset.name();
  result.enhancer = enhancer.spec();
  result.extractor = extractor.name();
  result.options = options;
  enhancer.reset();

  size_t total = dataset.size();
  if (options.max_frames > 0 && (total == 0 || options.max_frames < total)) total = options.max_frames;
  auto* list = dynamic_cast<io::ImageListDataset*>(&dataset);
  if (!list) dataset.rewind();

  // Frame k of the experiment: index k * step of the sequence (random access where possible).
  auto load = [&](size_t index, io::Frame& frame) -> bool {
    if (total > 0 && index >= total) return false;
    if (list) {
      if (index >= list->size()) return false;
      frame = list->load(index);
      return true;
    }
    while (auto f = dataset.next()) {
      if (f->index == index) {
        frame = std::move(*f);
        return true;
      }
    }
    return false;
  };

  Progress progress(fmt::format("matches {} [{}]", result.sequence, result.enhancer),
                    total > 0 ? (total + options.step - 1) / options.step : 0, options.progress);
  enhance::EnhanceOutput enhanced;
  std::vector<cv::KeyPoint> keypoints_prev, keypoints;
  cv::Mat descriptors_prev, descriptors;
  size_t index_prev = 0;
  bool have_prev = false;
  size_t done = 0;
  io::Frame frame;
  for (size_t index = 0; load(index, frame); index += options.step) {
    enhancer.apply_at(frame.image, frame.t_ns, enhanced);
    if (enhanced.gray.empty() || enhanced.gray.type() != CV_8UC1) {
      fail("matches: enhancer '{}' returned no 8-bit gray image for {}", result.enhancer, frame.path.string());
    }
    extractor.extract(enhanced.gray, keypoints, descriptors);
    if (have_prev) {
      PairMatches p = match_pair(keypoints_prev, descriptors_prev, keypoints, descriptors, options);
      p.frame_a = index_prev;
      p.frame_b = index;
      result.pairs.push_back(p);
    }
    std::swap(keypoints_prev, keypoints);
    descriptors_prev = descriptors.clone();
    index_prev = index;
    have_prev = true;
    progress.update(++done, result.pairs.empty() ? "" : fmt::format("mean {:.1f}", result.mean_inliers()));
  }
  progress.finish(fmt::format("mean {:.1f} inliers over {} pairs", result.mean_inliers(), result.pairs.size()));
  if (result.pairs.empty()) {
    fail("matches: {} has fewer than two frames {} apart", result.sequence, options.step);
  }
  return result;
}

std::string format_matching_table(const std::vector<MatchingResult>& results) {
  std::vector<std::string> sequences, enhancers;
  std::map<std::pair<std::string, std::string>, const MatchingResult*> cell;
  for (const auto& r : results) {
    if (std::find(sequences.begin(), sequences.end(), r.sequence) == sequences.end()) sequences.push_back(r.sequence);
    if (std::find(enhancers.begin(), enhancers.end(), r.enhancer) == enhancers.end()) enhancers.push_back(r.enhancer);
    cell[{r.sequence, r.enhancer}] = &r;
  }
  size_t w0 = 8;
  for (const auto& s : sequences) w0 = std::max(w0, s.size());
  std::string out;
  if (!results.empty()) {
    const auto& o = results.front().options;
    out += fmt::format("Mean F-RANSAC inliers ({} px, {}) between frames {} apart; extractor: {}\n",
                       o.ransac_threshold_px, o.ransac_confidence, o.step, results.front().extractor);
  }
  out += fmt::format("{:<{}}", "sequence", w0);
  for (const auto& e : enhancers) out += fmt::format("  {:>{}}", e, std::max<size_t>(8, e.size()));
  out += "\n";
  for (const auto& s : sequences) {
    out += fmt::format("{:<{}}", s, w0);
    for (const auto& e : enhancers) {
      const auto it = cell.find({s, e});
      const std::string v = it == cell.end() ? "-" : fmt::format("{:.1f}", it->second->mean_inliers());
      out += fmt::format("  {:>{}}", v, std::max<size_t>(8, e.size()));
    }
    out += "\n";
  }
  return out;
}

nlohmann::ordered_json matching_json(const std::vector<MatchingResult>& results) {
  nlohmann::ordered_json j = nlohmann::ordered_json::array();
  for (const auto& r : results) {
    j.push_back({{"sequence", r.sequence},
                 {"enhancer", r.enhancer},
                 {"extractor", r.extractor},
                 {"step", r.options.step},
                 {"ransac_threshold_px", r.options.ransac_threshold_px},
                 {"ransac_confidence", r.options.ransac_confidence},
                 {"pairs", r.pairs.size()},
                 {"mean_inliers", r.mean_inliers()},
                 {"mean_matches", r.mean_matches()},
                 {"mean_keypoints", r.mean_keypoints()}});
  }
  return j;
}

}  // namespace darkslam::eval
