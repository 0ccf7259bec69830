// The feature-matching experiment (paper, Table I) on a synthetic sequence and a few real frames.
#include <gtest/gtest.h>

#include <opencv2/features2d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <nlohmann/json.hpp>

#include "common/error.h"
#include "eval/matching.h"
#include "io/text.h"
#include "support/test_support.h"

using namespace darkslam;
using namespace darkslam::eval;
namespace fs = std::filesystem;

namespace {

// Test-local enhancers: the real ones live in enhance/.
class ScaleEnhancer : public enhance::Enhancer {
 public:
  explicit ScaleEnhancer(double gain) : gain_(gain) {}
  std::string spec() const override { return fmt::format("test-scale:{}", gain_); }
  void apply(const cv::Mat& in, enhance::EnhanceOutput& out) override {
    cv::Mat gray;
    if (in.channels() == 3) cv::cvtColor(in, gray, cv::COLOR_BGR2GRAY);
    else gray = in;
    gray.convertTo(out.gray, CV_8U, gain_);
    out.color.release();
  }

 private:
  double gain_;
};

class BrokenEnhancer : public enhance::Enhancer {
 public:
  std::string spec() const override { return "test-broken"; }
  void apply(const cv::Mat&, enhance::EnhanceOutput& out) override { out.gray.release(); }
};

// A stand-in for the project's extractor: OpenCV's ORB with fewer features, under its own name.
class SmallOrb : public FeatureExtractor {
 public:
  std::string name() const override { return "small-orb"; }
  void extract(const cv::Mat& gray, std::vector<cv::KeyPoint>& keypoints, cv::Mat& descriptors) override {
    orb_->detectAndCompute(gray, cv::noArray(), keypoints, descriptors);
  }

 private:
  cv::Ptr<cv::ORB> orb_ = cv::ORB::create(100);
};

// A textured scene seen by a camera sliding 4 px per frame.
void write_sequence(const fs::path& dir, int frames) {
  cv::RNG rng(12345);
  cv::Mat scene(560, 760, CV_8UC1, cv::Scalar(90));
  for (int i = 0; i < 900; ++i) {
    const cv::Point c(rng.uniform(0, scene.cols), rng.uniform(0, scene.rows));
    const int r = rng.uniform(3, 18);
    const int v = rng.uniform(0, 256);
    if (i % 2) cv::circle(scene, c, r, cv::Scalar(v), cv::FILLED);
    else cv::rectangle(scene, c, c + cv::Point(r, rng.uniform(3, 18)), cv::Scalar(v), cv::FILLED);
  }
  fs::create_directories(dir);
  for (int k = 0; k < frames; ++k) {
    const cv::Mat view = scene(cv::Rect(4 * k, 2 * k, 640, 480));
    cv::imwrite((dir / fmt::format("{:03d}.png", k)).string(), view);
  }
}

std::unique_ptr<io::Dataset> open_sequence(const fs::path& dir) {
  io::DatasetOptions o;
  o.fps = 30.0;
  return io::open_dataset("folder:" + dir.string(), o);
}

MatchingOptions quiet() {
  MatchingOptions o;
  o.progress = false;
  return o;
}

}  // namespace

TEST(Matching, DarkImagesKeepFewerMatchesThanBrightOnes) {
  test::TempDir dir;
  write_sequence(dir / "seq", 6);
  auto dataset = open_sequence(dir / "seq");
  auto orb = make_opencv_orb();
  ScaleEnhancer same(1.0), dark(0.08);
  const MatchingResult bright = run_matching(*dataset, same, *orb, quiet());
  const MatchingResult dim = run_matching(*dataset, dark, *orb, quiet());
  ASSERT_EQ(bright.pairs.size(), 5u);
  EXPECT_GT(bright.mean_inliers(), 300.0);
  EXPECT_LE(bright.mean_inliers(), bright.mean_matches());
  EXPECT_LT(dim.mean_inliers(), 0.5 * bright.mean_inliers());
  EXPECT_EQ(bright.enhancer, "test-scale:1");
  EXPECT_EQ(bright.sequence, "seq");
  EXPECT_NE(bright.extractor.find("opencv-orb(n=1000"), std::string::npos);
}

TEST(Matching, CountsAreReproducible) {
  test::TempDir dir;
  write_sequence(dir / "seq", 4);
  auto dataset = open_sequence(dir / "seq");
  auto orb = make_opencv_orb();
  ScaleEnhancer same(1.0);
  const MatchingResult a = run_matching(*dataset, same, *orb, quiet());
  const MatchingResult b = run_matching(*dataset, same, *orb, quiet());
  ASSERT_EQ(a.pairs.size(), b.pairs.size());
  for (size_t i = 0; i < a.pairs.size(); ++i) {
    EXPECT_EQ(a.pairs[i].matches, b.pairs[i].matches);
    EXPECT_EQ(a.pairs[i].inliers, b.pairs[i].inliers);
  }
}

TEST(Matching, StepAndMaxFramesChooseThePairs) {
  test::TempDir dir;
  write_sequence(dir / "seq", 7);
  auto dataset = open_sequence(dir / "seq");
  auto orb = make_opencv_orb();
  ScaleEnhancer same(1.0);
  MatchingOptions o = quiet();
  o.step = 3;
  const MatchingResult r = run_matching(*dataset, same, *orb, o);
  ASSERT_EQ(r.pairs.size(), 2u);  // (0, 3), (3, 6)
  EXPECT_EQ(r.pairs[1].frame_a, 3u);
  EXPECT_EQ(r.pairs[1].frame_b, 6u);
  o.step = 1;
  o.max_frames = 3;
  EXPECT_EQ(run_matching(*dataset, same, *orb, o).pairs.size(), 2u);
  o.step = 10;
  o.max_frames = 0;
  EXPECT_THROW(run_matching(*dataset, same, *orb, o), Error);  // no second frame
}

TEST(Matching, TheExtractorCanBeSwapped) {
  test::TempDir dir;
  write_sequence(dir / "seq", 3);
  auto dataset = open_sequence(dir / "seq");
  SmallOrb small;
  ScaleEnhancer same(1.0);
  const MatchingResult r = run_matching(*dataset, same, small, quiet());
  EXPECT_EQ(r.extractor, "small-orb");
  EXPECT_LE(r.mean_inliers(), 100.0);
  EXPECT_GT(r.mean_inliers(), 20.0);
  const std::string table = format_matching_table({r});
  EXPECT_NE(table.find("extractor: small-orb"), std::string::npos) << table;
  EXPECT_NE(table.find("test-scale:1"), std::string::npos) << table;
}

TEST(Matching, AnEnhancerWithoutOutputIsAnError) {
  test::TempDir dir;
  write_sequence(dir / "seq", 2);
  auto dataset = open_sequence(dir / "seq");
  auto orb = make_opencv_orb();
  BrokenEnhancer broken;
  EXPECT_THROW(run_matching(*dataset, broken, *orb, quiet()), Error);
}

TEST(Matching, FewerThanEightMatchesCountZero) {
  std::vector<cv::KeyPoint> k(5, cv::KeyPoint(10, 10, 7));
  cv::Mat d(5, 32, CV_8U, cv::Scalar(0));
  for (int i = 0; i < 5; ++i) d.at<uchar>(i, 0) = static_cast<uchar>(i * 40);
  const PairMatches p = match_pair(k, d, k, d, quiet());
  EXPECT_EQ(p.matches, 5u);
  EXPECT_EQ(p.inliers, 0u);
}

TEST(Matching, RealFramesOfTumFr1Rpy) {
  DARKSLAM_REQUIRE_SHARED();
  auto dataset = io::open_dataset((test::shared_dir() / "data" / "tum_fr1_rpy").string());
  auto orb = make_opencv_orb();
  ScaleEnhancer same(1.0), dark(0.12);  // roughly the "dark" level's exposure, without its noise
  MatchingOptions o = quiet();
  o.max_frames = 8;
  const MatchingResult lit = run_matching(*dataset, same, *orb, o);
  const MatchingResult dim = run_matching(*dataset, dark, *orb, o);
  EXPECT_EQ(lit.pairs.size(), 7u);
  EXPECT_GT(lit.mean_inliers(), 150.0);
  EXPECT_LT(dim.mean_inliers(), lit.mean_inliers());
  const auto j = matching_json({lit, dim});
  ASSERT_EQ(j.size(), 2u);
  EXPECT_EQ(j[0].at("sequence"), "tum_fr1_rpy");
  EXPECT_DOUBLE_EQ(j[0].at("mean_inliers").get<double>(), lit.mean_inliers());
}

TEST(Matching, TheProjectsExtractorIsNamed) {
  auto ours = make_extractor("darkslam");
  EXPECT_NE(ours->name().find("darkslam-orb"), std::string::npos);
  EXPECT_NE(ours->name().find("1000 features"), std::string::npos);
  EXPECT_NE(make_extractor("opencv", 500)->name().find("opencv-orb(n=500"), std::string::npos);
  EXPECT_THROW(make_extractor("sift"), Error);
}

namespace {
std::string q(const fs::path& p) { return fmt::format("'{}'", p.string()); }
}  // namespace

TEST(MatchesCli, TablePerSequenceAndEnhancerAndJson) {
  test::TempDir dir;
  write_sequence(dir / "seq", 4);
  const auto r = test::run_command(fmt::format("{} matches --dataset {} --fps 30 --enhancer none --enhancer gamma:2 "
                                               "--quiet --json {}",
                                               q(test::darkslam_exe()), q(dir / "seq"), q(dir / "m.json")));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("extractor: darkslam-orb"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("gamma"), std::string::npos) << r.output;
  const auto j = nlohmann::json::parse(io::read_file(dir / "m.json"));
  ASSERT_EQ(j.size(), 2u);
  EXPECT_EQ(j[0].at("sequence"), "seq");
  EXPECT_EQ(j[0].at("enhancer"), "none");
  EXPECT_EQ(j[0].at("pairs").get<int>(), 3);
  EXPECT_GT(j[0].at("mean_inliers").get<double>(), 100.0);
  EXPECT_LE(j[0].at("mean_inliers").get<double>(), j[0].at("mean_matches").get<double>());
  EXPECT_NE(j[1].at("enhancer").get<std::string>().find("gamma"), std::string::npos);
}

TEST(MatchesCli, ConfigSetsTheExtractor) {
  test::TempDir dir;
  write_sequence(dir / "seq", 3);
  const std::string exe = q(test::darkslam_exe());
  // The shipped strongest-corners settings: read, and named in the table's header.
  const fs::path shipped = test::source_dir() / "data" / "settings" / "orb_strongest.yaml";
  auto r = test::run_command(fmt::format("{} matches --dataset {} --fps 30 --config {} --features 500 --quiet", exe,
                                         q(dir / "seq"), q(shipped)));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("500 features"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("quadtree oversample 20, levels by scale"), std::string::npos) << r.output;

  test::write_file(dir / "bad.yaml", "%YAML:1.0\nORBextractor.quadtreeOversample: 0.5\n");
  r = test::run_command(fmt::format("{} matches --dataset {} --fps 30 --config {} --quiet", exe, q(dir / "seq"),
                                    q(dir / "bad.yaml")));
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("bad.yaml:2: ORBextractor.quadtreeOversample: expected a number >= 1, got '0.5'"),
            std::string::npos)
      << r.output;
  r = test::run_command(fmt::format("{} matches --dataset {} --fps 30 --config {} --quiet", exe, q(dir / "seq"),
                                    q(dir / "missing.yaml")));
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("missing.yaml"), std::string::npos) << r.output;
  r = test::run_command(fmt::format("{} matches --dataset {} --fps 30 --extractor opencv --config {} --quiet", exe,
                                    q(dir / "seq"), q(shipped)));
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("--extractor opencv"), std::string::npos) << r.output;
}

TEST(MatchesCli, Errors) {
  test::TempDir dir;
  write_sequence(dir / "seq", 2);
  const std::string exe = q(test::darkslam_exe());
  auto r = test::run_command(exe + " matches --enhancer none");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  r = test::run_command(exe + " matches --dataset " + q(dir / "seq") + " --fps 30 --extractor sift");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  r = test::run_command(exe + " matches --dataset " + q(dir / "seq") + " --fps 30 --enhancer nosuchmethod --quiet");
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("nosuchmethod"), std::string::npos) << r.output;
  r = test::run_command(exe + " matches --dataset " + q(dir / "missing") + " --quiet");
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("missing"), std::string::npos) << r.output;
}
