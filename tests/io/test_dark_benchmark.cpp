// The fixed low-light benchmark levels that later suites score against.
#include <gtest/gtest.h>

#include <opencv2/core.hpp>

#include "io/dataset.h"
#include "support/test_support.h"

using namespace darkslam;

TEST(DarkBenchmark, LevelsAreBuiltAndOrderedInBrightness) {
  DARKSLAM_REQUIRE_SHARED();
  const auto root = test::dark_benchmark_dir();
  ASSERT_FALSE(root.empty());
  // ../shared/README.md: mean brightness about 45 / 25 / 12 / 5 DN.
  const std::vector<std::pair<std::string, double>> levels = {
      {"shaded", 45}, {"semidark", 25}, {"dark", 12}, {"extreme", 5}};
  double previous = 256;
  for (const auto& [name, expected_dn] : levels) {
    auto d = io::open_dataset((root / ("fr1_rpy_" + name)).string());
    EXPECT_EQ(d->size(), 723u) << name;
    ASSERT_TRUE(d->ground_truth().has_value()) << name;
    double mean = 0;
    int n = 0;
    while (auto f = d->next()) {
      if (f->index % 60 == 0) mean += cv::mean(f->image)[0], ++n;
    }
    mean /= n;
    EXPECT_NEAR(mean, expected_dn, 0.35 * expected_dn) << name;
    EXPECT_LT(mean, previous) << name;
    previous = mean;
  }
}
