// The public C++ API (include/darkslam/darkslam.h), linked as users link it: libdarkslam.so only.
#include <gtest/gtest.h>

#include <darkslam/darkslam.h>

#include <fstream>
#include <opencv2/core.hpp>
#include <nlohmann/json.hpp>
#include <sstream>

#include "support/test_support.h"

namespace fs = std::filesystem;
using namespace darkslam;

namespace {

std::string tum() { return (test::shared_dir() / "data" / "tum_fr1_rpy").string(); }

std::string read(const fs::path& file) {
  std::ifstream in(file);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// The message of the std::exception f() throws.
template <typename F>
std::string thrown(F&& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "(no error)";
}

}  // namespace

// The acceptance check of the library: with the same frames, settings, seed and inline mapping,
// the library gives the CLI's poses bit for bit (their files are byte-identical).
TEST(Api, SameTrajectoryAsTheCli) {
  DARKSLAM_REQUIRE_SHARED();
  test::TempDir tmp;
  const size_t frames = 150;
  const auto cli = test::run_command(fmt::format("{} run --dataset {} --out {} --no-mapping-thread --seed 5 "
                                                 "--max-frames {} -q",
                                                 test::darkslam_exe().string(), tum(), (tmp / "cli").string(), frames));
  ASSERT_EQ(cli.exit_code, 0) << cli.output;

  Dataset dataset(tum());
  Options o;
  o.seed = 5;
  o.mapping_thread = false;
  System slam(dataset.settings_file(), o);
  size_t tracked = 0;
  for (size_t i = 0; i < frames; ++i) {
    auto f = dataset.next();
    ASSERT_TRUE(f);
    const TrackResult r = slam.track(f->image, f->t_ns);
    EXPECT_EQ(r.T_w_c.has_value(), r.state == TrackingState::Ok);
    tracked += r.T_w_c.has_value();
  }
  EXPECT_GT(tracked, frames / 2);
  EXPECT_EQ(slam.trajectory().size(), tracked) << "before finish(): one pose per tracked frame";
  slam.finish();
  const auto summary = nlohmann::json::parse(slam.write_outputs((tmp / "lib").string()));
  EXPECT_EQ(summary["frames"].get<size_t>(), frames);
  for (const char* file : {"trajectory.txt", "keyframes.txt", "states.txt", "diagnostics.txt"}) {
    EXPECT_EQ(read(tmp / "lib" / file), read(tmp / "cli" / file)) << file << " differs between the library and the CLI";
  }
  // The arrays are the file's poses.
  std::istringstream lines(read(tmp / "cli" / "trajectory.txt"));
  size_t file_poses = 0;
  for (std::string line; std::getline(lines, line);) file_poses += !line.empty() && line[0] != '#';
  EXPECT_EQ(slam.trajectory().size(), file_poses);
  // After it, also the initialization's reference frame (and the ROTATION_ONLY frames about it).
  EXPECT_GE(summary["frames_before_initialization"].get<size_t>(), 1u);
  EXPECT_EQ(file_poses, tracked + summary["frames_before_initialization"].get<size_t>());
  EXPECT_FALSE(slam.keyframes().empty());
  const auto points = slam.map_points();
  ASSERT_EQ(points.size(), summary["map_points"].get<size_t>());
  for (size_t i = 1; i < points.size(); ++i) ASSERT_LT(points[i - 1].id, points[i].id);
  EXPECT_GT(slam.save_map((tmp / "map.dsm").string()), 0u);
}

TEST(Api, BadInputIsAClearError) {
  test::TempDir tmp;
  EXPECT_NE(thrown([&] { System s((tmp / "missing.yaml").string()); }).find("missing.yaml"), std::string::npos);
  test::write_file(tmp / "nocam.yaml", "%YAML:1.0\nORBextractor.nFeatures: 500\n");
  EXPECT_NE(thrown([&] { System s((tmp / "nocam.yaml").string()); }).find("Camera.fx"), std::string::npos);

  EXPECT_NE(thrown([] { System s(Camera{}); }).find("fx and fy must be positive"), std::string::npos);
  Options o;
  o.vocabulary = "none";
  o.mapping_thread = false;
  Camera camera;
  camera.fx = camera.fy = 100;
  camera.cx = 32, camera.cy = 24;
  System slam(camera, o);
  const cv::Mat floats(48, 64, CV_32FC1, cv::Scalar(0.5));
  EXPECT_NE(thrown([&] { slam.track(floats, 1); }).find("expected an 8-bit gray or BGR image"), std::string::npos);
  const cv::Mat gray(48, 64, CV_8UC1, cv::Scalar(40));
  EXPECT_EQ(slam.track(gray, 100).state, TrackingState::NotInitialized);
  EXPECT_NE(thrown([&] { slam.track(gray, 100); }).find("does not increase"), std::string::npos);
  const cv::Mat other(50, 64, CV_8UC1, cv::Scalar(40));
  EXPECT_NE(thrown([&] { slam.track(other, 200); }).find("64x48"), std::string::npos);
  EXPECT_NE(thrown([&] { slam.write_outputs((tmp / "out").string()); }).find("finish()"), std::string::npos);
  slam.finish();
  EXPECT_NE(thrown([&] { slam.track(gray, 300); }).find("after finish()"), std::string::npos);
  EXPECT_NE(thrown([] { enhance_image(cv::Mat(8, 8, CV_8UC1), "nosuch"); }).find("nosuch"), std::string::npos);
}

TEST(Api, EnhanceAndEvaluateAsTheCli) {
  const cv::Mat dark(48, 64, CV_8UC3, cv::Scalar(6, 8, 10));
  const cv::Mat g = enhance_image(dark, "gamma:g=2");
  ASSERT_EQ(g.type(), CV_8UC1);
  ASSERT_EQ(g.size(), dark.size());
  EXPECT_GT(cv::mean(g)[0], 30.0) << "a gamma of 2 lifts 8 DN to about 45";

  DARKSLAM_REQUIRE_SHARED();
  test::TempDir tmp;
  const auto run = test::run_command(fmt::format("{} run --dataset {} --out {} --no-mapping-thread --max-frames 60 -q",
                                                 test::darkslam_exe().string(), tum(), tmp.path().string()));
  ASSERT_EQ(run.exit_code, 0) << run.output;
  const std::string gt = tum() + "/groundtruth.txt", est = (tmp / "trajectory.txt").string();
  const auto cli = test::run_command(fmt::format("{} eval --gt {} --est {} --json {}", test::darkslam_exe().string(),
                                                 gt, est, (tmp / "eval.json").string()));
  ASSERT_EQ(cli.exit_code, 0) << cli.output;
  EXPECT_EQ(nlohmann::json::parse(evaluate(gt, est)), nlohmann::json::parse(read(tmp / "eval.json")));
  EXPECT_NE(thrown([&] { evaluate(gt, (tmp / "none.txt").string()); }).find("none.txt"), std::string::npos);
}
