// `darkslam eval` end to end: the executable built with the tests.
#include <gtest/gtest.h>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <fstream>

#include "io/text.h"
#include "support/test_support.h"

using namespace darkslam;
namespace fs = std::filesystem;

namespace {

std::string q(const fs::path& p) { return fmt::format("'{}'", p.string()); }

std::string eval_cmd(const std::string& args) { return q(test::darkslam_exe()) + " eval " + args; }

// A small circle at 20 Hz with its own copy moved 5 mm: a valid pair without ../shared.
void write_pair(const test::TempDir& dir) {
  std::string gt, est;
  for (int i = 0; i < 100; ++i) {
    const double t = 100.0 + 0.05 * i;
    const double a = 0.1 * i;
    gt += fmt::format("{:.6f} {:.6f} {:.6f} {:.6f} 0 0 {:.9f} {:.9f}\n", t, std::cos(a), std::sin(a), 0.01 * i,
                      std::sin(a / 2), std::cos(a / 2));
    est += fmt::format("{:.6f} {:.6f} {:.6f} {:.6f} 0 0 {:.9f} {:.9f}\n", t, std::cos(a) + 0.005, std::sin(a), 0.01 * i,
                       std::sin(a / 2), std::cos(a / 2));
  }
  test::write_file(dir / "gt.txt", gt);
  test::write_file(dir / "est.txt", est);
}

}  // namespace

TEST(EvalCli, PrintsTheTableAndWritesJson) {
  test::TempDir dir;
  write_pair(dir);
  const auto r = test::run_command(eval_cmd("--gt " + q(dir / "gt.txt") + " --est " + q(dir / "est.txt") +
                                            " --align se3 --json " + q(dir / "out" / "r.json")));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("ATE (m)"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("RPE trans"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("CR 1.0000"), std::string::npos) << r.output;

  const auto j = nlohmann::json::parse(io::read_file(dir / "out" / "r.json"));
  EXPECT_EQ(j.at("matched").get<int>(), 100);
  EXPECT_DOUBLE_EQ(j.at("scale").get<double>(), 1.0);
  for (const char* group : {"ate", "aoe_deg"}) {
    for (const char* key : {"rmse", "mean", "median", "std", "min", "max"}) {
      EXPECT_TRUE(j.at(group).at(key).is_number()) << group << "." << key;
    }
  }
  EXPECT_TRUE(j.at("rpe").at("trans_m").at("rmse").is_number());
  EXPECT_TRUE(j.at("rpe").at("rot_deg").at("rmse").is_number());
  EXPECT_EQ(j.at("rpe").at("pairs").get<int>(), 99);
  EXPECT_NEAR(j.at("ate").at("rmse").get<double>(), 0.0, 1e-6);  // se3 absorbs the constant 5 mm
  EXPECT_NEAR(j.at("cr").get<double>(), 1.0, 1e-12);
  EXPECT_NEAR(j.at("cr_t").get<double>(), 1.0, 1e-12);
  EXPECT_TRUE(j.at("c_ate_rmse").is_number());
}

TEST(EvalCli, NoAlignmentKeepsTheOffset) {
  test::TempDir dir;
  write_pair(dir);
  const auto r = test::run_command(eval_cmd("--gt " + q(dir / "gt.txt") + " --est " + q(dir / "est.txt") +
                                            " --align none --json " + q(dir / "r.json")));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto j = nlohmann::json::parse(io::read_file(dir / "r.json"));
  EXPECT_NEAR(j.at("ate").at("rmse").get<double>(), 0.005, 1e-6);
}

TEST(EvalCli, UsageErrorsExitTwo) {
  test::TempDir dir;
  write_pair(dir);
  auto r = test::run_command(eval_cmd("--gt " + q(dir / "gt.txt") + " --est " + q(dir / "est.txt") + " --bogus 1"));
  EXPECT_EQ(r.exit_code, 2) << r.output;
  r = test::run_command(eval_cmd("--est " + q(dir / "est.txt")));
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("--gt"), std::string::npos) << r.output;
  r = test::run_command(eval_cmd("--gt " + q(dir / "gt.txt") + " --est " + q(dir / "est.txt") + " --align affine"));
  EXPECT_EQ(r.exit_code, 2) << r.output;
}

TEST(EvalCli, MissingOrMalformedFilesExitOneWithAClearMessage) {
  test::TempDir dir;
  write_pair(dir);
  auto r = test::run_command(eval_cmd("--gt " + q(dir / "nope.txt") + " --est " + q(dir / "est.txt")));
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("nope.txt"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("not found"), std::string::npos) << r.output;

  test::write_file(dir / "bad.txt", "100.0 0 0 0 0 0 0 1\n100.05 0 0 zero 0 0 0 1\n");
  r = test::run_command(eval_cmd("--gt " + q(dir / "gt.txt") + " --est " + q(dir / "bad.txt")));
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("bad.txt:2"), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("nan"), std::string::npos) << r.output;

  test::write_file(dir / "empty.txt", "# nothing here\n");
  r = test::run_command(eval_cmd("--gt " + q(dir / "gt.txt") + " --est " + q(dir / "empty.txt") + " --format tum"));
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("empty"), std::string::npos) << r.output;
}

TEST(EvalCli, PlotIsAValidPng) {
  if (std::system("command -v gnuplot >/dev/null 2>&1") != 0) GTEST_SKIP() << "gnuplot is not installed (apt-get install gnuplot-nox)";
  test::TempDir dir;
  write_pair(dir);
  const fs::path png = dir / "plots" / "run.png";
  const auto r = test::run_command(eval_cmd("--gt " + q(dir / "gt.txt") + " --est " + q(dir / "est.txt") + " --plot " + q(png)));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  std::ifstream in(png, std::ios::binary);
  std::string header(24, '\0');
  in.read(header.data(), 24);
  ASSERT_TRUE(in) << "no PNG at " << png;
  EXPECT_EQ(header.substr(0, 8), std::string("\x89PNG\r\n\x1a\n", 8));
  // IHDR: width and height, big-endian, at bytes 16..23.
  auto be32 = [&](size_t at) {
    uint32_t v = 0;
    for (size_t i = 0; i < 4; ++i) v = v << 8 | static_cast<unsigned char>(header[at + i]);
    return v;
  };
  EXPECT_EQ(be32(16), 1400u);
  EXPECT_EQ(be32(20), 620u);
  EXPECT_GT(fs::file_size(png), 10'000u);
  // Nothing temporary left beside it.
  size_t files = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(png.parent_path())) ++files;
  EXPECT_EQ(files, 1u);
}

TEST(EvalCli, FrameSpanFromRgbTxtOrDatasetGivesTheReferenceCr) {
  DARKSLAM_REQUIRE_SHARED();
  test::TempDir dir;
  const fs::path data = test::shared_dir() / "data" / "tum_fr1_rpy";
  const fs::path est = test::shared_dir() / "oracle" / "cr" / "welllit_none_r1.txt";
  const std::string common = "--gt " + q(data / "groundtruth.txt") + " --est " + q(est) + " --rot-from orientations ";
  auto r = test::run_command(eval_cmd(common + "--frames " + q(data / "rgb.txt") + " --json " + q(dir / "a.json")));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  r = test::run_command(eval_cmd(common + "--dataset " + q(data) + " --json " + q(dir / "b.json")));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  r = test::run_command(eval_cmd(common + " --json " + q(dir / "c.json")));  // no span: CR capped
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto a = nlohmann::json::parse(io::read_file(dir / "a.json"));
  const auto b = nlohmann::json::parse(io::read_file(dir / "b.json"));
  const auto c = nlohmann::json::parse(io::read_file(dir / "c.json"));
  EXPECT_NEAR(a.at("cr").get<double>(), 0.9723842017514654, 1e-9);  // cr/expected.json, this case
  EXPECT_EQ(a.at("cr").get<double>(), b.at("cr").get<double>());
  EXPECT_LT(c.at("cr").get<double>(), 0.9);
}

TEST(EvalCli, NoCorrectPoseGivesNullNotNan) {
  DARKSLAM_REQUIRE_SHARED();
  test::TempDir dir;
  const fs::path data = test::shared_dir() / "data" / "tum_fr1_rpy";
  const auto r = test::run_command(eval_cmd("--gt " + q(data / "groundtruth.txt") + " --est " +
                                            q(test::shared_dir() / "oracle" / "cr" / "welllit_none_r2.txt") +
                                            " --frames " + q(data / "rgb.txt") + " --json " + q(dir / "r.json")));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const std::string text = io::read_file(dir / "r.json");
  EXPECT_EQ(text.find("NaN"), std::string::npos);
  const auto j = nlohmann::json::parse(text);
  EXPECT_TRUE(j.at("c_ate_rmse").is_null());
  EXPECT_EQ(j.at("cr").get<double>(), 0.0);
  EXPECT_NE(r.output.find("C-ATE RMSE n/a"), std::string::npos) << r.output;
}

TEST(EvalCli, StateLogAddsTrackingSummary) {
  test::TempDir dir;
  write_pair(dir);
  std::string states = "# timestamp state map_id\n";
  for (int i = 0; i < 100; ++i) {
    const char* state = i < 10 ? "NOT_INITIALIZED" : (i >= 50 && i < 55 ? "LOST" : "OK");
    states += fmt::format("{:.6f} {} {}\n", 100.0 + 0.05 * i, state, i < 10 ? -1 : (i < 55 ? 0 : 1));
  }
  test::write_file(dir / "states.txt", states);
  const auto r = test::run_command(eval_cmd("--gt " + q(dir / "gt.txt") + " --est " + q(dir / "est.txt") +
                                            " --states " + q(dir / "states.txt") + " --json " + q(dir / "r.json")));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("initialized after 0.50 s"), std::string::npos) << r.output;
  const auto j = nlohmann::json::parse(io::read_file(dir / "r.json")).at("tracking");
  EXPECT_EQ(j.at("frames").get<int>(), 100);
  EXPECT_EQ(j.at("ok").get<int>(), 85);
  EXPECT_EQ(j.at("lost").get<int>(), 5);
  EXPECT_EQ(j.at("not_initialized").get<int>(), 10);
  EXPECT_EQ(j.at("losses").get<int>(), 1);
  EXPECT_EQ(j.at("maps").get<int>(), 2);
  EXPECT_NEAR(j.at("init_time_s").get<double>(), 0.5, 1e-9);
}
