#include <gtest/gtest.h>

#include <fstream>

#include <nlohmann/json.hpp>

#include "support/test_support.h"

using namespace darkslam;

TEST(FeaturesCommand, ComparesBothExtractorsOnASequence) {
  DARKSLAM_REQUIRE_SHARED();
  test::TempDir dir;
  const auto dataset = test::shared_dir() / "data" / "tum_fr1_rpy";
  const auto r = test::run_command(test::darkslam_exe().string() + " features -q --dataset " + dataset.string() +
                                   " --max-frames 6 --step 2 --json " + (dir / "out.json").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("darkslam ORB"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("OpenCV ORB"), std::string::npos) << r.output;
  std::ifstream in(dir / "out.json");
  const auto j = nlohmann::json::parse(in);
  EXPECT_EQ(j["frames"], 6);
  ASSERT_EQ(j["extractors"].size(), 2u);
  for (const auto& e : j["extractors"]) {
    EXPECT_GT(e["features_mean"].get<double>(), 900.0);
    EXPECT_GT(e["inliers_mean"].get<double>(), 50.0) << e.dump();  // frames 2 apart share most of the view
    EXPECT_LE(e["inliers_mean"].get<double>(), e["matches_mean"].get<double>());
  }
}

TEST(FeaturesCommand, EnhancesFramesBeforeExtraction) {
  DARKSLAM_REQUIRE_SHARED();
  test::TempDir dir;
  const auto dataset = test::shared_dir() / "data" / "tum_fr1_rpy";
  const auto r = test::run_command(test::darkslam_exe().string() + " features -q --dataset " + dataset.string() +
                                   " --max-frames 3 --enhancer gamma:2 --json " + (dir / "out.json").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  std::ifstream in(dir / "out.json");
  const auto j = nlohmann::json::parse(in);
  EXPECT_EQ(j["enhancer"], "gamma:g=2");
  EXPECT_EQ(test::run_command(test::darkslam_exe().string() + " features -q --max-frames 3 --enhancer nosuch --dataset " +
                              dataset.string())
                .exit_code,
            1);
}

TEST(FeaturesCommand, ReportsBadArguments) {
  DARKSLAM_REQUIRE_SHARED();
  const auto dataset = test::shared_dir() / "data" / "tum_fr1_rpy";
  const std::string exe = test::darkslam_exe().string() + " features -q ";
  EXPECT_EQ(test::run_command(exe).exit_code, 2) << "--dataset is required";
  const auto bad = test::run_command(exe + "--max-frames 3 --descriptor fancy --dataset " + dataset.string());
  EXPECT_EQ(bad.exit_code, 1);
  EXPECT_NE(bad.output.find("--descriptor"), std::string::npos) << bad.output;
  EXPECT_EQ(test::run_command(exe + "--dataset /nonexistent/path").exit_code, 1);
}
