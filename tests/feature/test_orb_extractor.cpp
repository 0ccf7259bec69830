#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <numeric>

#include <opencv2/features2d.hpp>
#include <opencv2/imgproc.hpp>

#include "common/error.h"
#include "feature/orb_descriptor.h"
#include "feature/orb_extractor.h"
#include "feature_test_data.h"
#include "support/test_support.h"

using namespace darkslam;
using namespace darkslam::feature;

namespace {

int hamming(const cv::Mat& a, int ia, const cv::Mat& b, int ib) {
  return static_cast<int>(cv::norm(a.row(ia), b.row(ib), cv::NORM_HAMMING));
}

struct Extracted {
  std::vector<cv::KeyPoint> keypoints;
  cv::Mat descriptors;
};

Extracted extract(const cv::Mat& image, const OrbExtractorOptions& options = {}) {
  OrbExtractor extractor(options);
  Extracted e;
  extractor.extract(image, e.keypoints, e.descriptors);
  return e;
}

// Fraction of the keypoints of `a` whose position maps (by `map`) well inside image `b_size` and
// that have a keypoint of `b` within `radius_px` * scale of the mapped position whose descriptor
// differs by at most `max_bits`.
template <typename Map>
double matchable_fraction(const Extracted& a, const Extracted& b, cv::Size b_size, Map map, int max_bits,
                          double radius_px) {
  int eligible = 0, matched = 0;
  const double border = 25;
  for (size_t i = 0; i < a.keypoints.size(); ++i) {
    const cv::Point2f p = map(a.keypoints[i].pt);
    if (p.x < border || p.y < border || p.x > b_size.width - border || p.y > b_size.height - border) continue;
    ++eligible;
    const double r = radius_px * std::pow(1.2, a.keypoints[i].octave);
    for (size_t j = 0; j < b.keypoints.size(); ++j) {
      const cv::Point2f d = b.keypoints[j].pt - p;
      if (d.x * d.x + d.y * d.y > r * r) continue;
      if (hamming(a.descriptors, static_cast<int>(i), b.descriptors, static_cast<int>(j)) <= max_bits) {
        ++matched;
        break;
      }
    }
  }
  return eligible > 0 ? static_cast<double>(matched) / eligible : 0.0;
}

}  // namespace

TEST(OrbExtractor, ReturnsTheRequestedCountWithConsistentFields) {
  DARKSLAM_REQUIRE_SHARED();
  const cv::Mat image = test::tum_rpy_frame(200);
  ASSERT_FALSE(image.empty());
  OrbExtractor extractor;
  std::vector<cv::KeyPoint> keypoints;
  cv::Mat descriptors;
  extractor.extract(image, keypoints, descriptors);
  EXPECT_EQ(keypoints.size(), 1000u);
  ASSERT_EQ(descriptors.rows, static_cast<int>(keypoints.size()));
  EXPECT_EQ(descriptors.cols, 32);
  EXPECT_EQ(descriptors.type(), CV_8U);
  int previous_octave = 0;
  for (const cv::KeyPoint& kp : keypoints) {
    ASSERT_GE(kp.octave, previous_octave) << "keypoints are grouped by level";
    previous_octave = kp.octave;
    ASSERT_LT(kp.octave, extractor.n_levels());
    const float s = extractor.scale_factors()[kp.octave];
    // At least 19 px from the border of the keypoint's own level.
    EXPECT_GE(kp.pt.x, kOrbEdgeThreshold * s - 1e-3f);
    EXPECT_GE(kp.pt.y, kOrbEdgeThreshold * s - 1e-3f);
    EXPECT_LE(kp.pt.x, image.cols - kOrbEdgeThreshold * s + 1e-3f);
    EXPECT_LE(kp.pt.y, image.rows - kOrbEdgeThreshold * s + 1e-3f);
    EXPECT_GE(kp.angle, 0.0f);
    EXPECT_LT(kp.angle, 360.0f);
    EXPECT_GE(kp.response, 7.0f);
    EXPECT_FLOAT_EQ(kp.size, 31.0f * s);
  }
  const auto counts = extractor.last_level_counts();
  EXPECT_EQ(std::accumulate(counts.begin(), counts.end(), 0), 1000);
  for (int l = 0; l < extractor.n_levels(); ++l) {
    EXPECT_EQ(extractor.last_level_stats()[l].kept, counts[l]);
    EXPECT_EQ(std::count_if(keypoints.begin(), keypoints.end(), [&](const cv::KeyPoint& k) { return k.octave == l; }),
              counts[l]);
  }
}

TEST(OrbExtractor, ScaleConstantsFollowOrbSlam2) {
  OrbExtractorOptions o;
  o.scale_factor = 1.2;
  o.n_levels = 8;
  OrbExtractor extractor(o);
  ASSERT_EQ(extractor.n_levels(), 8);
  for (int l = 0; l < 8; ++l) {
    const double s = std::pow(1.2, l);
    EXPECT_NEAR(extractor.scale_factors()[l], s, 1e-5);
    EXPECT_NEAR(extractor.inv_scale_factors()[l], 1.0 / s, 1e-6);
    EXPECT_NEAR(extractor.level_sigma2()[l], s * s, 1e-4);
    EXPECT_NEAR(extractor.inv_level_sigma2()[l], 1.0 / (s * s), 1e-6);
  }
  // Shares proportional to level area: each level gets 1/1.44 of the previous one.
  const auto& t = extractor.level_targets();
  EXPECT_EQ(std::accumulate(t.begin(), t.end(), 0), 1000);
  for (int l = 1; l < 7; ++l) EXPECT_NEAR(static_cast<double>(t[l]) / t[l - 1], 1 / 1.44, 0.02) << "level " << l;
  o.per_level_by_area = false;
  const OrbExtractor by_scale(o);
  const auto& t_scale = by_scale.level_targets();
  for (int l = 1; l < 7; ++l) EXPECT_NEAR(static_cast<double>(t_scale[l]) / t_scale[l - 1], 1 / 1.2, 0.02);
}

TEST(OrbExtractor, OptionsComeFromSettingsAndAreValidated) {
  io::Settings p;
  p.set("ORBextractor.nFeatures", "1500");
  p.set("ORBextractor.nLevels", "6");
  p.set("ORBextractor.iniThFAST", "18");
  p.set("ORBextractor.minThFAST", "5");
  const auto o = OrbExtractorOptions::from(p);
  EXPECT_EQ(o.n_features, 1500);
  EXPECT_EQ(o.n_levels, 6);
  EXPECT_EQ(o.ini_th_fast, 18);
  EXPECT_EQ(o.min_th_fast, 5);
  EXPECT_FALSE(o.adaptive_threshold);

  io::Settings settings;
  settings.set("ORBextractor.nFeatures", "800");
  settings.set("ORBextractor.adaptiveThreshold", "1");
  settings.set("ORBextractor.adaptiveRatio", "0.7");
  settings.set("ORBextractor.adaptiveMinThFAST", "2");
  const auto s = OrbExtractorOptions::from(settings);
  EXPECT_EQ(s.n_features, 800);
  EXPECT_TRUE(s.adaptive_threshold);
  EXPECT_DOUBLE_EQ(s.adaptive_ratio, 0.7);
  EXPECT_EQ(s.adaptive_min_th, 2);
  EXPECT_NE(s.describe().find("adaptive"), std::string::npos);

  OrbExtractorOptions bad;
  bad.min_th_fast = 30;  // above ini_th_fast
  EXPECT_THROW(OrbExtractor{bad}, Error);
  bad = {};
  bad.scale_factor = 1.0;
  EXPECT_THROW(OrbExtractor{bad}, Error);
  OrbExtractor extractor;
  std::vector<cv::KeyPoint> k;
  cv::Mat d;
  EXPECT_THROW(extractor.extract(cv::Mat(100, 100, CV_8UC3, cv::Scalar::all(0)), k, d), Error);
}

TEST(OrbExtractor, DeterministicAndParallelEqualsSerial) {
  const cv::Mat image = test::noise_texture({640, 480}, 60, 7);
  OrbExtractorOptions serial;
  serial.parallel = false;
  const Extracted a = extract(image), b = extract(image, serial);
  OrbExtractor reused;
  Extracted c;
  reused.extract(test::noise_texture({320, 240}, 60, 8), c.keypoints, c.descriptors);  // other size first
  reused.extract(image, c.keypoints, c.descriptors);
  ASSERT_EQ(a.keypoints.size(), b.keypoints.size());
  ASSERT_EQ(a.keypoints.size(), c.keypoints.size());
  for (size_t i = 0; i < a.keypoints.size(); ++i) {
    ASSERT_EQ(a.keypoints[i].pt, b.keypoints[i].pt);
    ASSERT_EQ(a.keypoints[i].pt, c.keypoints[i].pt);
    ASSERT_EQ(a.keypoints[i].angle, b.keypoints[i].angle);
  }
  EXPECT_EQ(cv::norm(a.descriptors, b.descriptors, cv::NORM_HAMMING), 0);
  EXPECT_EQ(cv::norm(a.descriptors, c.descriptors, cv::NORM_HAMMING), 0);
}

TEST(OrbExtractor, DescriptorBackendsShareKeypoints) {
  const cv::Mat image = test::noise_texture({640, 480}, 60, 9);
  OrbExtractorOptions builtin, opencv;
  builtin.descriptor = DescriptorBackend::Builtin;
  opencv.descriptor = DescriptorBackend::OpenCV;
  const Extracted a = extract(image, builtin), b = extract(image, opencv);
  ASSERT_EQ(a.keypoints.size(), b.keypoints.size());
  for (size_t i = 0; i < a.keypoints.size(); ++i) {
    ASSERT_EQ(a.keypoints[i].pt, b.keypoints[i].pt);
    ASSERT_EQ(a.keypoints[i].angle, b.keypoints[i].angle);
  }
  EXPECT_EQ(b.descriptors.rows, static_cast<int>(b.keypoints.size()));
  EXPECT_GT(cv::norm(a.descriptors, b.descriptors, cv::NORM_HAMMING), 0) << "different patterns";
}

TEST(OrbExtractor, EarlierDescriptorsSurviveTheNextCall) {
  OrbExtractor extractor;
  std::vector<cv::KeyPoint> k;
  cv::Mat d;
  extractor.extract(test::noise_texture({640, 480}, 60, 21), k, d);
  const cv::Mat kept = d;  // shares the data, as FrameFeatures::build does
  const cv::Mat copy = d.clone();
  extractor.extract(test::noise_texture({640, 480}, 60, 22), k, d);
  EXPECT_EQ(cv::norm(kept, copy, cv::NORM_HAMMING), 0);
  EXPECT_GT(cv::norm(d, copy, cv::NORM_HAMMING), 0);
}

// The descriptor itself: recomputed at the rotated position with the re-measured angle, a
// keypoint's descriptor should change by few bits.
TEST(OrbExtractor, SteeredBriefIsRotationInvariant) {
  DARKSLAM_REQUIRE_SHARED();
  const cv::Mat image = test::tum_rpy_frame(200);
  ASSERT_FALSE(image.empty());
  const Extracted a = extract(image);
  cv::Mat smoothed;
  cv::GaussianBlur(image, smoothed, cv::Size(7, 7), 2, 2, cv::BORDER_REFLECT_101);
  for (double degrees : {30.0, 90.0}) {
    const cv::Point2f center(image.cols / 2.0f, image.rows / 2.0f);
    const cv::Mat R = cv::getRotationMatrix2D(center, degrees, 1.0);
    cv::Mat rotated;
    cv::warpAffine(image, rotated, R, image.size(), cv::INTER_LINEAR);
    cv::Mat rotated_smoothed;
    cv::GaussianBlur(rotated, rotated_smoothed, cv::Size(7, 7), 2, 2, cv::BORDER_REFLECT_101);
    std::vector<cv::KeyPoint> original, moved;
    for (const cv::KeyPoint& kp : a.keypoints) {
      if (kp.octave != 0) continue;
      const cv::Point2f p(static_cast<float>(R.at<double>(0, 0) * kp.pt.x + R.at<double>(0, 1) * kp.pt.y + R.at<double>(0, 2)),
                          static_cast<float>(R.at<double>(1, 0) * kp.pt.x + R.at<double>(1, 1) * kp.pt.y + R.at<double>(1, 2)));
      if (p.x < 20 || p.y < 20 || p.x > image.cols - 21 || p.y > image.rows - 21) continue;
      original.push_back(kp);
      cv::KeyPoint m = kp;
      m.pt = cv::Point2f(std::round(p.x), std::round(p.y));
      m.angle = intensity_centroid_angle(rotated, cv::Point(cvRound(m.pt.x), cvRound(m.pt.y)));
      moved.push_back(m);
    }
    ASSERT_GT(original.size(), 100u);
    cv::Mat d1(static_cast<int>(original.size()), 32, CV_8U), d2(static_cast<int>(moved.size()), 32, CV_8U);
    steered_brief(smoothed, original, d1);
    steered_brief(rotated_smoothed, moved, d2);
    int close = 0;
    for (int i = 0; i < d1.rows; ++i) close += hamming(d1, i, d2, i) <= 50;
    const double fraction = static_cast<double>(close) / d1.rows;
    EXPECT_GE(fraction, 0.8) << degrees << " degrees";
    // The measured angle turns with the image (angles grow clockwise in image coordinates,
    // getRotationMatrix2D turns counter-clockwise on screen).
    int consistent = 0;
    for (size_t i = 0; i < original.size(); ++i) {
      const double expected = std::fmod(original[i].angle - degrees + 720.0, 360.0);
      const double diff = std::abs(std::remainder(moved[i].angle - expected, 360.0));
      consistent += diff < 10.0;
    }
    EXPECT_GE(static_cast<double>(consistent) / original.size(), 0.8) << degrees << " degrees";
  }
}

// The whole extractor: of the keypoints that stay in view, at least 60% are found again in the
// rotated frame at the right place with a descriptor within 50 bits.
TEST(OrbExtractor, RotatedFrameKeepsDescriptorsMatchable) {
  DARKSLAM_REQUIRE_SHARED();
  const cv::Mat image = test::tum_rpy_frame(200);
  ASSERT_FALSE(image.empty());
  const Extracted a = extract(image);
  {
    const cv::Point2f center(image.cols / 2.0f, image.rows / 2.0f);
    const cv::Mat R = cv::getRotationMatrix2D(center, 30.0, 1.0);
    cv::Mat rotated;
    cv::warpAffine(image, rotated, R, image.size(), cv::INTER_LINEAR);
    const Extracted b = extract(rotated);
    const double f = matchable_fraction(a, b, rotated.size(), [&](cv::Point2f p) {
      return cv::Point2f(static_cast<float>(R.at<double>(0, 0) * p.x + R.at<double>(0, 1) * p.y + R.at<double>(0, 2)),
                         static_cast<float>(R.at<double>(1, 0) * p.x + R.at<double>(1, 1) * p.y + R.at<double>(1, 2)));
    }, 50, 3.0);
    EXPECT_GE(f, 0.6) << "30 degrees";
  }
  {
    cv::Mat rotated;
    cv::rotate(image, rotated, cv::ROTATE_90_CLOCKWISE);
    const Extracted b = extract(rotated);
    const float h = static_cast<float>(image.rows);
    const double f = matchable_fraction(a, b, rotated.size(), [&](cv::Point2f p) { return cv::Point2f(h - 1 - p.y, p.x); },
                                        50, 3.0);
    EXPECT_GE(f, 0.6) << "90 degrees";
  }
}

// A frame shrunk by 1.44 = 1.2^2 shows the same structure two pyramid levels lower: matched
// keypoints sit at the mapped position and mostly two octaves apart, with sizes in ratio.
TEST(OrbExtractor, ScaleChangeMovesFeaturesAcrossPyramidLevels) {
  DARKSLAM_REQUIRE_SHARED();
  const cv::Mat image = test::tum_rpy_frame(200);
  ASSERT_FALSE(image.empty());
  const double k = 1.44;
  cv::Mat small;
  cv::resize(image, small, cv::Size(), 1 / k, 1 / k, cv::INTER_AREA);
  OrbExtractor extractor;
  Extracted big, little;
  extractor.extract(image, big.keypoints, big.descriptors);
  for (int l = 0; l < extractor.n_levels(); ++l) {
    EXPECT_NEAR(extractor.level_image(l).cols, image.cols / std::pow(1.2, l), 1.0);
    EXPECT_NEAR(extractor.level_image(l).rows, image.rows / std::pow(1.2, l), 1.0);
  }
  extractor.extract(small, little.keypoints, little.descriptors);
  int matched = 0, near_two = 0, eligible = 0;
  std::array<int, 7> histogram{};  // octave difference -2..4
  for (size_t i = 0; i < little.keypoints.size(); ++i) {
    const cv::KeyPoint& kp = little.keypoints[i];
    if (kp.octave > 5) continue;  // its counterpart would be beyond the top level
    ++eligible;
    const cv::Point2f p = kp.pt * static_cast<float>(k);
    int best = -1, best_bits = 51;
    for (size_t j = 0; j < big.keypoints.size(); ++j) {
      const cv::Point2f d = big.keypoints[j].pt - p;
      const double r = 3.0 * std::pow(1.2, big.keypoints[j].octave);
      if (d.x * d.x + d.y * d.y > r * r) continue;
      const int bits = hamming(little.descriptors, static_cast<int>(i), big.descriptors, static_cast<int>(j));
      if (bits < best_bits) best_bits = bits, best = static_cast<int>(j);
    }
    if (best < 0) continue;
    ++matched;
    const int diff = big.keypoints[best].octave - kp.octave;
    ++histogram[std::clamp(diff + 2, 0, 6)];
    near_two += std::abs(diff - 2) <= 1;
  }
  EXPECT_GE(matched, eligible / 3) << "of " << eligible << " keypoints";
  EXPECT_EQ(std::max_element(histogram.begin(), histogram.end()) - histogram.begin(), 4)
      << "two octaves apart is the most common difference";
  EXPECT_GE(near_two, matched * 8 / 10) << "octave difference 2 +- 1";
}

// Keypoints found on coarse levels must land where the corner is in the input image. White
// squares on grey at known sub-pixel positions (anti-aliased by 8x8 supersampling); FAST's own
// offset at a corner points into the square, so it cancels over the four corners of all squares,
// and what remains per level is the error of mapping level coordinates to the input image
// (pt * scale, as ORB-SLAM2 does, is 0.3-1.5 px off here, growing with the level).
TEST(OrbExtractor, CoarseLevelPositionsAreUnbiased) {
  constexpr int kW = 640, kH = 480, kSuper = 8, kSide = 44;
  std::vector<cv::Point2f> corners;
  cv::Mat big(kH * kSuper, kW * kSuper, CV_8UC1, cv::Scalar(60));
  cv::RNG rng(7);
  for (int gy = 0; gy < 5; ++gy) {
    for (int gx = 0; gx < 7; ++gx) {
      const float x0 = 30.0f + 84.0f * static_cast<float>(gx) + rng.uniform(0.0f, 20.0f);
      const float y0 = 30.0f + 84.0f * static_cast<float>(gy) + rng.uniform(0.0f, 20.0f);
      // Square covering [x0, x0 + side] in continuous coordinates where pixel i spans [i - 0.5, i + 0.5].
      const cv::Point p0(cvRound((x0 + 0.5f) * kSuper), cvRound((y0 + 0.5f) * kSuper));
      const cv::Point p1(p0.x + kSide * kSuper, p0.y + kSide * kSuper);
      cv::rectangle(big, cv::Rect(p0, p1), cv::Scalar(200), cv::FILLED);
      const float ax = static_cast<float>(p0.x) / kSuper - 0.5f, ay = static_cast<float>(p0.y) / kSuper - 0.5f;
      for (float cx : {ax, ax + kSide})
        for (float cy : {ay, ay + kSide}) corners.emplace_back(cx, cy);
    }
  }
  cv::Mat image;
  cv::resize(big, image, cv::Size(kW, kH), 0, 0, cv::INTER_AREA);

  OrbExtractorOptions options;
  options.n_features = 2000;
  OrbExtractor extractor(options);
  Extracted e;
  extractor.extract(image, e.keypoints, e.descriptors);
  std::vector<cv::Point2d> sum(static_cast<size_t>(extractor.n_levels()));
  std::vector<int> count(static_cast<size_t>(extractor.n_levels()), 0);
  for (const cv::KeyPoint& kp : e.keypoints) {
    const double reach = 2.5 * extractor.scale_factors()[static_cast<size_t>(kp.octave)];
    const cv::Point2f* nearest = nullptr;
    double best = reach * reach;
    for (const cv::Point2f& c : corners) {
      const cv::Point2f d = kp.pt - c;
      const double d2 = d.dot(d);
      if (d2 < best) best = d2, nearest = &c;
    }
    if (!nearest) continue;
    sum[static_cast<size_t>(kp.octave)] += cv::Point2d(kp.pt - *nearest);
    ++count[static_cast<size_t>(kp.octave)];
  }
  int checked = 0;
  for (int l = 1; l < extractor.n_levels(); ++l) {
    const size_t i = static_cast<size_t>(l);
    if (count[i] < 40) continue;
    ++checked;
    const cv::Point2d mean = sum[i] / count[i];
    // A tenth of a level pixel is left of FAST's own offsets (0.04-0.10 measured); pt * scale
    // gives 0.2-0.5 of one.
    const double tolerance = 0.15 * extractor.scale_factors()[i];
    EXPECT_LT(std::abs(mean.x), tolerance) << "level " << l << ", " << count[i] << " corners";
    EXPECT_LT(std::abs(mean.y), tolerance) << "level " << l << ", " << count[i] << " corners";
  }
  EXPECT_GE(checked, 5) << "levels with at least 40 corner keypoints";
}

// A strongly textured quadrant must not take the features of the rest of the image.
TEST(OrbExtractor, FeaturesAreSpreadOverTheImage) {
  cv::Mat image = test::noise_texture({640, 480}, 25, 11);
  test::noise_texture({320, 240}, 90, 12).copyTo(image(cv::Rect(0, 0, 320, 240)));
  auto max_over_mean = [&](const std::vector<cv::KeyPoint>& kps) {
    constexpr int kGrid = 4;
    std::vector<int> cells(kGrid * kGrid, 0);
    int n = 0;
    for (const cv::KeyPoint& kp : kps) {
      if (kp.octave != 0) continue;
      const int c = std::min(kGrid - 1, static_cast<int>(kp.pt.x * kGrid / image.cols));
      const int r = std::min(kGrid - 1, static_cast<int>(kp.pt.y * kGrid / image.rows));
      ++cells[r * kGrid + c];
      ++n;
    }
    return *std::max_element(cells.begin(), cells.end()) / (static_cast<double>(n) / cells.size());
  };
  const Extracted ours = extract(image);
  OrbExtractorOptions single;  // one level so that every feature counts in the grid
  single.n_levels = 1;
  const Extracted ours_single = extract(image, single);
  auto orb = cv::ORB::create(1000, 1.2f, 1);
  std::vector<cv::KeyPoint> theirs;
  orb->detect(image, theirs);
  const double r_ours = max_over_mean(ours.keypoints), r_single = max_over_mean(ours_single.keypoints),
               r_theirs = max_over_mean(theirs);
  // The quadtree's last round splits the most populated nodes first (as ORB-SLAM2), which gives
  // textured parts of a level somewhat more than their share; cv::ORB gives them ~5x.
  EXPECT_LT(r_ours, 2.5);
  EXPECT_LT(r_single, 1.6);
  EXPECT_GT(r_theirs, r_single) << "the response-ranked detector clusters; ours should not";
}

// On a low-contrast frame most cells find nothing at threshold 20; the fallback threshold must
// engage there and supply the corners.
TEST(OrbExtractor, FallbackThresholdEngagesOnLowContrast) {
  DARKSLAM_REQUIRE_SHARED();
  cv::Mat low;
  test::tum_rpy_frame(200).convertTo(low, CV_8U, 0.25, 100);
  OrbExtractor with_fallback;
  Extracted a;
  with_fallback.extract(low, a.keypoints, a.descriptors);
  const OrbLevelStats& s0 = with_fallback.last_level_stats()[0];
  EXPECT_GT(s0.cells_fallback, s0.cells / 2);
  EXPECT_LT(s0.cells_empty, s0.cells_fallback);
  const auto weak = std::count_if(a.keypoints.begin(), a.keypoints.end(), [](const cv::KeyPoint& k) { return k.response < 20; });
  EXPECT_GT(weak, static_cast<long>(a.keypoints.size() / 2));

  OrbExtractorOptions no_fallback;
  no_fallback.min_th_fast = no_fallback.ini_th_fast;
  const Extracted b = extract(low, no_fallback);
  EXPECT_LT(b.keypoints.size() * 2, a.keypoints.size()) << b.keypoints.size() << " without the fallback, "
                                                         << a.keypoints.size() << " with it";
}

// Darker still, even the fallback finds little; thresholds from the local contrast recover the
// corners, and leave a well-lit frame's thresholds where they were.
TEST(OrbExtractor, AdaptiveThresholdFollowsLocalContrast) {
  DARKSLAM_REQUIRE_SHARED();
  const cv::Mat image = test::tum_rpy_frame(200);
  cv::Mat dark;
  image.convertTo(dark, CV_8U, 0.06, 4);
  OrbExtractorOptions adaptive;
  adaptive.adaptive_threshold = true;
  const Extracted fixed = extract(dark);
  OrbExtractor extractor(adaptive);
  Extracted ours;
  extractor.extract(dark, ours.keypoints, ours.descriptors);
  const double dark_threshold = extractor.last_level_stats()[0].mean_ini_threshold;
  EXPECT_GT(ours.keypoints.size(), fixed.keypoints.size() * 2);
  EXPECT_LT(dark_threshold, 7.0);
  extractor.extract(image, ours.keypoints, ours.descriptors);
  const double lit_threshold = extractor.last_level_stats()[0].mean_ini_threshold;
  EXPECT_GT(lit_threshold, 2 * dark_threshold);
  EXPECT_EQ(ours.keypoints.size(), 1000u);
}

namespace {

// `clean` plus white Gaussian noise of `sigma` levels (seeded), saturated to 8 bits.
cv::Mat with_noise(const cv::Mat& clean, double sigma, uint64_t seed) {
  cv::Mat noise(clean.size(), CV_32F), f;
  cv::RNG rng(seed);
  rng.fill(noise, cv::RNG::NORMAL, 0.0, sigma);
  clean.convertTo(f, CV_32F);
  f += noise;
  cv::Mat out;
  f.convertTo(out, CV_8U);
  return out;
}

// Fraction of the keypoints of `a` with a keypoint of `b` at the same level within 2 px.
double repeatability(const std::vector<cv::KeyPoint>& a, const std::vector<cv::KeyPoint>& b) {
  if (a.empty()) return 0.0;
  int repeated = 0;
  for (const cv::KeyPoint& p : a) {
    repeated += std::any_of(b.begin(), b.end(), [&](const cv::KeyPoint& q) {
      return q.octave == p.octave && cv::norm(q.pt - p.pt) <= 2.0 * std::pow(1.2, p.octave);
    });
  }
  return static_cast<double>(repeated) / static_cast<double>(a.size());
}

}  // namespace

TEST(OrbExtractor, LevelNoiseSigmaMeasuresWhiteNoiseOnAShadedImage) {
  cv::Mat ramp(480, 640, CV_8UC1);
  for (int y = 0; y < ramp.rows; ++y) {
    for (int x = 0; x < ramp.cols; ++x) ramp.at<uint8_t>(y, x) = static_cast<uint8_t>(40 + (x + y) / 8);
  }
  for (double sigma : {1.5, 3.0, 8.0}) {
    EXPECT_NEAR(level_noise_sigma(with_noise(ramp, sigma, 3)), sigma, 0.1 * sigma) << sigma;
  }
  EXPECT_LT(level_noise_sigma(ramp), 0.8);  // rounding of the ramp only
}

// Noise alone: ORB-SLAM2's fixed 20 / 7 finds corners all over a flat noisy frame; thresholds
// above the measured noise find few.
TEST(OrbExtractor, NoiseAwareThresholdsFindFewCornersOnNoiseAlone) {
  const cv::Mat flat(480, 640, CV_8UC1, cv::Scalar(128));
  const cv::Mat noisy = with_noise(flat, 6.0, 5);
  OrbExtractorOptions aware;
  aware.noise_aware = true;
  const Extracted fixed = extract(noisy);
  OrbExtractor extractor(aware);
  Extracted ours;
  extractor.extract(noisy, ours.keypoints, ours.descriptors);
  EXPECT_NEAR(extractor.last_level_stats()[0].noise_sigma, 6.0, 0.6);
  std::printf("noise alone (sigma 6): %zu keypoints with fixed 20 / 7, %zu noise-aware (level-0 sigma %.2f)\n",
              fixed.keypoints.size(), ours.keypoints.size(), extractor.last_level_stats()[0].noise_sigma);
  EXPECT_GT(fixed.keypoints.size(), 500u);
  EXPECT_LT(ours.keypoints.size(), fixed.keypoints.size() / 8) << ours.keypoints.size() << " vs " << fixed.keypoints.size();
}

// A real frame with strong noise (as after a large gain): the corners the noise-aware
// thresholds keep repeat between two noise draws more often than the fixed thresholds' do, and
// a clean frame keeps ORB-SLAM2's thresholds (its measured noise is below 20 / 3).
TEST(OrbExtractor, NoiseAwareCornersRepeatAcrossNoiseDraws) {
  DARKSLAM_REQUIRE_SHARED();
  const cv::Mat image = test::tum_rpy_frame(200);
  OrbExtractorOptions aware;
  aware.noise_aware = true;
  const cv::Mat a = with_noise(image, 8.0, 1), b = with_noise(image, 8.0, 2);
  const double fixed_rep = repeatability(extract(a).keypoints, extract(b).keypoints);
  const double aware_rep = repeatability(extract(a, aware).keypoints, extract(b, aware).keypoints);
  OrbExtractorOptions flat_cells = aware;
  flat_cells.noise_flat_sigmas = 2.0;  // darkslam run's default: 3.5 sigma in flat cells, 2 in the others
  flat_cells.noise_structured_factor = 2.0;
  const double flat_rep = repeatability(extract(a, flat_cells).keypoints, extract(b, flat_cells).keypoints);
  std::printf("repeatability between two noise draws (sigma 8): fixed %.3f, noise-aware %.3f (flat cells only %.3f)\n",
              fixed_rep, aware_rep, flat_rep);
  EXPECT_GT(aware_rep, fixed_rep + 0.05) << aware_rep << " vs " << fixed_rep;
  // The flat-cell rule gives most of that back: with noise this strong a textured cell's
  // fallback of 2 sigma lets noise corners in (the trade for SLAM's weak real corners at
  // moderate noise, docs/benchmarks.md).
  EXPECT_GT(flat_rep, fixed_rep + 0.05) << flat_rep << " vs " << fixed_rep;
  EXPECT_LT(flat_rep, aware_rep) << flat_rep << " vs " << aware_rep;
  OrbExtractor extractor(aware);
  Extracted clean;
  extractor.extract(image, clean.keypoints, clean.descriptors);
  EXPECT_DOUBLE_EQ(extractor.last_level_stats()[0].mean_ini_threshold, 20.0);
  EXPECT_EQ(clean.keypoints.size(), extract(image).keypoints.size());
}

// A low-contrast real frame with moderate noise (an enhanced dim frame): most cells find
// nothing at the first threshold. Raising every cell's fallback to 3.5 sigma drops their weak
// real corners; 3.5 sigma only where the cell's deviation is under 2 sigma, and 2 sigma (here
// ORB-SLAM2's 7) in the others, keeps them, and a frame of noise alone still yields few corners.
TEST(OrbExtractor, NoiseFloorSparesCellsWithStructure) {
  DARKSLAM_REQUIRE_SHARED();
  cv::Mat low;
  test::tum_rpy_frame(200).convertTo(low, CV_8U, 0.35, 90);
  const cv::Mat noisy = with_noise(low, 3.0, 7);
  OrbExtractorOptions every_cell;
  every_cell.noise_aware = true;
  OrbExtractorOptions flat_cells = every_cell;
  flat_cells.noise_flat_sigmas = 2.0;  // darkslam run's default
  flat_cells.noise_structured_factor = 2.0;
  OrbExtractor a(every_cell), b(flat_cells);
  Extracted ea, eb;
  a.extract(noisy, ea.keypoints, ea.descriptors);
  b.extract(noisy, eb.keypoints, eb.descriptors);
  const OrbLevelStats &sa = a.last_level_stats()[0], &sb = b.last_level_stats()[0];
  const int floor_min = static_cast<int>(std::ceil(every_cell.noise_min_factor * sa.noise_sigma));
  auto under_floor = [&](const Extracted& e) {
    return std::count_if(e.keypoints.begin(), e.keypoints.end(),
                         [&](const cv::KeyPoint& k) { return k.octave == 0 && k.response < floor_min; });
  };
  std::printf("level 0: sigma %.2f, fallback floor %d; empty cells %d (every cell) / %d (flat cells only); "
              "keypoints %zu / %zu, under the floor %ld / %ld\n",
              sa.noise_sigma, floor_min, sa.cells_empty, sb.cells_empty, ea.keypoints.size(), eb.keypoints.size(),
              static_cast<long>(under_floor(ea)), static_cast<long>(under_floor(eb)));
  ASSERT_GT(floor_min, every_cell.min_th_fast);  // the floor is above ORB-SLAM2's 7 here
  EXPECT_EQ(under_floor(ea), 0);
  EXPECT_GT(under_floor(eb), 20);
  EXPECT_LT(sb.cells_empty, sa.cells_empty);

  const cv::Mat noise_alone = with_noise(cv::Mat(480, 640, CV_8UC1, cv::Scalar(128)), 6.0, 5);
  EXPECT_LT(extract(noise_alone, flat_cells).keypoints.size(), extract(noise_alone).keypoints.size() / 8);
}

TEST(OrbExtractor, DefaultsFollowTheImageSizeUnlessASettingsFileSetsThem) {
  const io::Settings none;
  OrbExtractorOptions vga;
  vga.fit_to_image({640, 480}, none);
  EXPECT_EQ(vga.n_features, 1000);
  EXPECT_EQ(vga.n_levels, 8);
  EXPECT_EQ(vga.cell_size, 30);
  OrbExtractorOptions small;
  small.fit_to_image({240, 180}, none);
  EXPECT_EQ(small.n_features, 300);
  EXPECT_EQ(small.n_levels, 4);  // 180 / 1.2^3 = 104 px, the last level of at least 100 px
  EXPECT_EQ(small.cell_size, 15);
  OrbExtractorOptions wide;
  wide.fit_to_image({1226, 370}, none);
  EXPECT_EQ(wide.n_features, 1477);
  EXPECT_EQ(wide.n_levels, 8);
  EXPECT_EQ(wide.cell_size, 36);

  io::Settings file;
  file.set("ORBextractor.nFeatures", "2000");
  file.set("ORBextractor.nLevels", "6");
  OrbExtractorOptions set = OrbExtractorOptions::from(file);
  set.fit_to_image({240, 180}, file);
  EXPECT_EQ(set.n_features, 2000);
  EXPECT_EQ(set.n_levels, 6);
  EXPECT_EQ(set.cell_size, 15);
}

TEST(OrbExtractor, NoiseAwareSettingsAreReadAndValidated) {
  io::Settings settings;
  settings.set("ORBextractor.noiseAware", "1");
  settings.set("ORBextractor.noiseFactorIni", "5");
  settings.set("ORBextractor.noiseFactorMin", "4");
  settings.set("ORBextractor.noiseFlatCellSigmas", "2.5");
  const auto o = OrbExtractorOptions::from(settings);
  EXPECT_DOUBLE_EQ(o.noise_flat_sigmas, 2.5);
  EXPECT_TRUE(o.noise_aware);
  EXPECT_DOUBLE_EQ(o.noise_ini_factor, 5.0);
  EXPECT_DOUBLE_EQ(o.noise_min_factor, 4.0);
  EXPECT_NE(o.describe().find("noise-aware (5 / 4 sigma)"), std::string::npos) << o.describe();

  auto message = [](const io::Settings& s) {
    try {
      OrbExtractorOptions::from(s);
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  io::Settings two;
  two.set("ORBextractor.noiseAware", "2");
  EXPECT_NE(message(two).find("ORBextractor.noiseAware: expected 0 or 1, got '2'"), std::string::npos) << message(two);
  io::Settings inverted;
  inverted.set("ORBextractor.noiseFactorIni", "2");
  inverted.set("ORBextractor.noiseFactorMin", "3");
  EXPECT_NE(message(inverted).find("noise factors 2 / 3"), std::string::npos) << message(inverted);
  io::Settings negative;
  negative.set("ORBextractor.noiseFlatCellSigmas", "-1");
  EXPECT_NE(message(negative).find("ORBextractor.noiseFlatCellSigmas"), std::string::npos) << message(negative);
  io::Settings structured_over;
  structured_over.set("ORBextractor.noiseFactorStructured", "4");
  EXPECT_NE(message(structured_over).find("the structured floor at most noise_min_factor = 3.5"), std::string::npos)
      << message(structured_over);
}
