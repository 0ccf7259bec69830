// darkslam matches: the paper's feature-matching experiment (Table I). Per sequence and
// enhancer, the mean number of ORB matches between consecutive frames that survive a
// fundamental-matrix RANSAC (1 px, 0.99); see src/eval/matching.h.
#include <fmt/format.h>

#include <cstdio>

#include "command.h"
#include "common/error.h"
#include "enhance/enhancer.h"
#include "eval/matching.h"
#include "feature/orb_extractor.h"
#include "io/atomic_file.h"
#include "io/dataset.h"
#include "io/settings.h"

namespace {

struct MatchesArgs {
  std::vector<std::string> datasets;
  std::vector<std::string> enhancers{"none"};
  std::string extractor = "darkslam";
  std::string config;  // ORB-SLAM2 settings: ORBextractor.* keys for the darkslam extractor
  int features = 1000;
  size_t step = 1;
  size_t max_frames = 0;
  double fps = 0.0;
  std::string models;
  std::string json;
  bool quiet = false;
};

int run_matches(const MatchesArgs& a) {
  using namespace darkslam;
  enhance::EnhancerOptions enhancer_options;
  enhancer_options.models_dir = a.models;
  // Every spec is checked before the first (long) run.
  std::vector<std::unique_ptr<enhance::Enhancer>> enhancers;
  for (const auto& spec : a.enhancers) enhancers.push_back(enhance::make_enhancer(spec, enhancer_options));
  std::unique_ptr<eval::FeatureExtractor> extractor;
  if (a.config.empty()) {
    extractor = eval::make_extractor(a.extractor, a.features);
  } else {
    if (a.extractor != "darkslam") {
      fail("--config {}: its ORBextractor.* keys configure the darkslam extractor, not --extractor {}", a.config,
           a.extractor);
    }
    feature::OrbExtractorOptions o = feature::OrbExtractorOptions::from(io::Settings::load(a.config));
    o.n_features = a.features;
    o.validate();
    extractor = eval::make_darkslam_orb(o);
  }

  eval::MatchingOptions options;
  options.step = a.step;
  options.max_frames = a.max_frames;
  options.progress = !a.quiet;
  io::DatasetOptions dataset_options;
  dataset_options.fps = a.fps;

  std::vector<eval::MatchingResult> results;
  for (const auto& spec : a.datasets) {
    auto dataset = io::open_dataset(spec, dataset_options);
    for (auto& enhancer : enhancers) results.push_back(eval::run_matching(*dataset, *enhancer, *extractor, options));
  }
  std::fputs(eval::format_matching_table(results).c_str(), stdout);
  if (!a.json.empty()) {
    io::write_text_atomic(a.json, eval::matching_json(results).dump(2) + "\n");
    std::printf("wrote %s\n", a.json.c_str());
  }
  std::fflush(stdout);
  return 0;
}

darkslam::app::RunFn setup(CLI::App& sub) {
  auto a = std::make_shared<MatchesArgs>();
  sub.add_option("--dataset", a->datasets, "Sequence (dataset spec); repeat for several")->required();
  sub.add_option("--enhancer", a->enhancers,
                 "Enhancer spec (as for darkslam enhance, e.g. none, hist, gamma:2, sci:medium); repeat for several")
      ->capture_default_str();
  sub.add_option("--extractor", a->extractor, "Feature extractor: darkslam (the project's ORB) or opencv (cv::ORB)")
      ->check(CLI::IsMember({"darkslam", "opencv"}))
      ->capture_default_str();
  sub.add_option("--config", a->config,
                 "Settings YAML (ORB-SLAM2 format) whose ORBextractor.* keys configure the darkslam extractor "
                 "(--features sets the count)");
  sub.add_option("--features", a->features, "Features per frame")->check(CLI::PositiveNumber)->capture_default_str();
  sub.add_option("--step", a->step, "Pair frames K apart: (0, K), (K, 2K), ...")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  sub.add_option("--max-frames", a->max_frames, "Use only the first N frames of each sequence (0: all)")
      ->capture_default_str();
  sub.add_option("--fps", a->fps, "Frame rate of a plain image folder (its frames carry no timestamps)");
  sub.add_option("--models", a->models,
                 "Folder of the learned models' weights; default $DARKSLAM_MODELS, then ../shared/models");
  sub.add_option("--json", a->json, "Write the results as JSON to this file");
  sub.add_flag("--quiet", a->quiet, "No progress line");
  return [a] { return run_matches(*a); };
}

darkslam::app::Registration reg{"matches",
                                "Feature-matching experiment (paper Table I): F-RANSAC inliers between consecutive "
                                "frames per sequence and enhancer",
                                setup};

}  // namespace
