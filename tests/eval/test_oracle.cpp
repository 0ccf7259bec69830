// The reference numbers in ../shared/oracle: evo's APE/RPE (trajectories/expected.json) and the
// project's Correct Rate definition (cr/expected.json). Each case is its own test.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <fmt/format.h>

#include <cmath>
#include <regex>

#include "eval/evaluate.h"
#include "io/text.h"
#include "io/trajectory.h"
#include "support/test_support.h"

using namespace darkslam;
using namespace darkslam::eval;
namespace fs = std::filesystem;

namespace {

// The oracle files write a missing value as a bare NaN, which JSON does not allow: read it as null.
nlohmann::json read_oracle(const fs::path& file) {
  const std::string text = std::regex_replace(io::read_file(file), std::regex(R"(\bNaN\b)"), "null");
  return nlohmann::json::parse(text);
}

fs::path oracle_dir(const char* sub) { return test::shared_dir() / "oracle" / sub; }

// Case names for the test list, read when the tests are registered; one placeholder (which
// skips) when ../shared is absent.
std::vector<std::string> case_names(const char* sub) {
  std::vector<std::string> names;
  if (!test::shared_dir().empty() && fs::exists(oracle_dir(sub) / "expected.json")) {
    const auto cases = read_oracle(oracle_dir(sub) / "expected.json");
    for (size_t i = 0; i < cases.size(); ++i) {
      const auto& c = cases[i];
      std::string name = fmt::format("{}_{}_{}_{}", i, c.value("metric", std::string("cr")), c.at("est").get<std::string>(),
                                     c.at("align").get<std::string>());
      if (c.contains("rot_from")) name += fmt::format("_{}", c["rot_from"].get<std::string>());
      if (c.contains("pose_relation")) {
        name += c["pose_relation"].get<std::string>().find("rotation") == 0 ? "_rot" : "_trans";
      }
      if (c.contains("delta")) name += fmt::format("_d{}", c["delta"].get<int>());
      for (char& ch : name)
        if (!std::isalnum(static_cast<unsigned char>(ch))) ch = '_';
      names.push_back(name);
    }
  }
  if (names.empty()) names.push_back("shared_data_missing");
  return names;
}

size_t case_index(const std::string& name) { return std::stoul(name.substr(0, name.find('_'))); }

void expect_rel(double actual, const nlohmann::json& expected, const char* what) {
  const double e = expected.get<double>();
  EXPECT_LE(std::fabs(actual - e), 1e-6 * std::max(std::fabs(e), 1e-12))
      << what << ": got " << fmt::format("{:.17g}", actual) << ", expected " << fmt::format("{:.17g}", e);
}

}  // namespace

class EvoOracle : public ::testing::TestWithParam<std::string> {};

TEST_P(EvoOracle, Reproduced) {
  DARKSLAM_REQUIRE_SHARED();
  const auto cases = read_oracle(oracle_dir("trajectories") / "expected.json");
  const auto& c = cases.at(case_index(GetParam()));
  const auto gt = read_trajectory_for_eval(oracle_dir("trajectories") / c.at("gt").get<std::string>(), {}, true);
  const auto est = read_trajectory_for_eval(oracle_dir("trajectories") / c.at("est").get<std::string>(), {}, false);

  AssocOptions assoc;
  assoc.mode = AssocMode::Evo;
  assoc.max_diff_s = c.at("max_diff").get<double>();
  const Association pairs = associate(est, gt, assoc);
  AlignOptions align;
  align.mode = parse_align_mode(c.at("align").get<std::string>());
  const Sim3 S = fit_alignment(pairs, align);
  const bool rotation = c.at("pose_relation").get<std::string>().find("rotation angle in degrees") == 0;

  ErrorStats stats;
  if (c.at("metric") == "ape") {
    EXPECT_EQ(pairs.size(), c.at("matched").get<size_t>());
    const PoseErrors errors = absolute_errors(pairs, S);
    stats = error_stats(rotation ? errors.rot_deg : errors.trans_m, "APE");
  } else {
    ASSERT_EQ(c.at("delta_unit"), "frames");
    RpeOptions rpe;
    rpe.delta = c.at("delta").get<double>();
    const RpeResult r = relative_errors(pairs, S, rpe);
    EXPECT_EQ(r.pairs, c.at("pairs").get<size_t>());
    stats = rotation ? r.rot_deg : r.trans_m;
  }
  expect_rel(stats.rmse, c.at("rmse"), "rmse");
  expect_rel(stats.mean, c.at("mean"), "mean");
  expect_rel(stats.median, c.at("median"), "median");
  expect_rel(stats.std, c.at("std"), "std");
  expect_rel(stats.min, c.at("min"), "min");
  expect_rel(stats.max, c.at("max"), "max");
  expect_rel(stats.sse, c.at("sse"), "sse");
}

INSTANTIATE_TEST_SUITE_P(Cases, EvoOracle, ::testing::ValuesIn(case_names("trajectories")),
                         [](const auto& param_info) { return param_info.param; });

class CorrectRateOracle : public ::testing::TestWithParam<std::string> {};

TEST_P(CorrectRateOracle, Reproduced) {
  DARKSLAM_REQUIRE_SHARED();
  const fs::path dir = oracle_dir("cr");
  const auto cases = read_oracle(dir / "expected.json");
  const auto& c = cases.at(case_index(GetParam()));
  const auto gt = read_trajectory_for_eval(dir / c.at("gt").get<std::string>(), {}, true);
  const auto est = read_trajectory_for_eval(dir / c.at("est").get<std::string>(), {}, false);

  EvalOptions options;
  options.frames = read_frame_span(dir / c.at("frames").get<std::string>());
  options.assoc.mode = AssocMode::Evo;  // "evo nearest, max_diff 0.02 s"
  options.assoc.max_diff_s = 0.02;
  options.align.mode = parse_align_mode(c.at("align").get<std::string>());
  options.align.rotation = parse_rotation_source(c.at("rot_from").get<std::string>());
  options.cr.ate_threshold_m = c.at("ate_threshold_m").get<double>();
  options.cr.aoe_threshold_deg = c.at("aoe_threshold_deg").get<double>();
  options.cr.max_pose_interval_s = c.at("max_pose_interval_s").get<double>();
  options.cr_max_gap_s = 0.5;  // "interp (0.5 s bracket)"
  const EvalResult r = evaluate(est, gt, options);

  EXPECT_EQ(r.matched, c.at("matched").get<size_t>());
  expect_rel(r.alignment.s, c.at("scale"), "scale");
  expect_rel(r.ate_m.rmse, c.at("ate_rmse"), "ATE RMSE");
  if (c.at("cr").get<double>() == 0.0) {
    EXPECT_EQ(r.cr.cr, 0.0);
  } else {
    expect_rel(r.cr.cr, c.at("cr"), "CR");
  }
  if (c.at("cr_t").get<double>() == 0.0) {
    EXPECT_EQ(r.cr.cr_t, 0.0);
  } else {
    expect_rel(r.cr.cr_t, c.at("cr_t"), "CR-T");
  }
  if (c.at("c_ate_rmse").is_null()) {
    EXPECT_FALSE(r.cr.c_ate_rmse_m.has_value()) << "C-ATE " << *r.cr.c_ate_rmse_m << ", expected none";
  } else {
    ASSERT_TRUE(r.cr.c_ate_rmse_m.has_value());
    expect_rel(*r.cr.c_ate_rmse_m, c.at("c_ate_rmse"), "C-ATE RMSE");
  }
}

INSTANTIATE_TEST_SUITE_P(Cases, CorrectRateOracle, ::testing::ValuesIn(case_names("cr")),
                         [](const auto& param_info) { return param_info.param; });
