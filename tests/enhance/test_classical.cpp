#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include <cmath>

#include "common/error.h"
#include "enhance/enhancer.h"

using namespace darkslam;
using namespace darkslam::enhance;

namespace {

// A dark gradient with texture, gray and as BGR.
cv::Mat dark_gray() {
  cv::Mat m(48, 64, CV_8UC1);
  for (int y = 0; y < m.rows; ++y)
    for (int x = 0; x < m.cols; ++x) m.at<uint8_t>(y, x) = static_cast<uint8_t>((x / 2 + y / 3 + (x * y) % 7) % 60);
  return m;
}

cv::Mat dark_bgr() {
  cv::Mat b = dark_gray(), g, r;
  cv::flip(b, g, 1);
  cv::flip(b, r, 0);
  cv::Mat bgr;
  cv::merge(std::vector<cv::Mat>{b, g, r}, bgr);
  return bgr;
}

int max_abs_diff(const cv::Mat& a, const cv::Mat& b) {
  EXPECT_EQ(a.size(), b.size());
  EXPECT_EQ(a.type(), b.type());
  if (a.size() != b.size() || a.type() != b.type()) return 999;
  return static_cast<int>(cv::norm(a, b, cv::NORM_INF));
}

}  // namespace

TEST(ClassicalEnhancers, NoneCopiesTheGrayImage) {
  const cv::Mat in = dark_gray();
  EnhanceOutput out;
  out.color = cv::Mat(2, 2, CV_8UC3);  // stale content from another enhancer must not survive
  make_enhancer("none")->apply(in, out);
  EXPECT_EQ(max_abs_diff(out.gray, in), 0);
  EXPECT_NE(out.gray.data, in.data);
  EXPECT_TRUE(out.color.empty());
  cv::Mat expected;
  cv::cvtColor(dark_bgr(), expected, cv::COLOR_BGR2GRAY);
  make_enhancer("none")->apply(dark_bgr(), out);
  EXPECT_EQ(max_abs_diff(out.gray, expected), 0);
}

TEST(ClassicalEnhancers, GammaFollowsTheFormula) {
  const cv::Mat in = dark_gray();
  for (double g : {2.0, 4.0, 0.5}) {
    EnhanceOutput out;
    make_enhancer("gamma:" + std::to_string(g))->apply(in, out);
    ASSERT_EQ(out.gray.type(), CV_8UC1);
    for (int y = 0; y < in.rows; ++y)
      for (int x = 0; x < in.cols; ++x) {
        const double expected = 255.0 * std::pow(in.at<uint8_t>(y, x) / 255.0, 1.0 / g);
        ASSERT_LE(std::fabs(out.gray.at<uint8_t>(y, x) - expected), 0.5 + 1e-9) << "g " << g;
      }
  }
  cv::Mat levels(1, 256, CV_8UC1);
  for (int i = 0; i < 256; ++i) levels.at<uint8_t>(i) = static_cast<uint8_t>(i);
  EnhanceOutput out;
  make_enhancer("gamma:4")->apply(levels, out);
  EXPECT_EQ(out.gray.at<uint8_t>(0), 0);
  EXPECT_EQ(out.gray.at<uint8_t>(16), 128);  // 255 (16/255)^0.25 = 127.9
  EXPECT_EQ(out.gray.at<uint8_t>(255), 255);
  make_enhancer("gamma:1")->apply(levels, out);
  EXPECT_EQ(max_abs_diff(out.gray, levels), 0);
}

TEST(ClassicalEnhancers, HistAndClaheAreOpenCVs) {
  const cv::Mat in = dark_gray();
  EnhanceOutput out;
  cv::Mat expected;
  make_enhancer("hist")->apply(in, out);
  cv::equalizeHist(in, expected);
  EXPECT_EQ(max_abs_diff(out.gray, expected), 0);
  double lo, hi;
  cv::minMaxLoc(out.gray, &lo, &hi);
  EXPECT_EQ(hi, 255);  // stretched to the full range

  make_enhancer("clahe:clip=3,tiles=4")->apply(in, out);
  cv::createCLAHE(3, {4, 4})->apply(in, expected);
  EXPECT_EQ(max_abs_diff(out.gray, expected), 0);
  EXPECT_TRUE(out.color.empty());

  // Colour input: the method runs on its gray.
  cv::Mat gray;
  cv::cvtColor(dark_bgr(), gray, cv::COLOR_BGR2GRAY);
  make_enhancer("hist")->apply(dark_bgr(), out);
  cv::equalizeHist(gray, expected);
  EXPECT_EQ(max_abs_diff(out.gray, expected), 0);
}

TEST(ClassicalEnhancers, RejectsOtherImageTypes) {
  EnhanceOutput out;
  const auto e = make_enhancer("gamma:2");
  EXPECT_THROW(e->apply(cv::Mat(), out), Error);
  EXPECT_THROW(e->apply(cv::Mat(4, 4, CV_16UC1, cv::Scalar(0)), out), Error);
  try {
    e->apply(cv::Mat(4, 4, CV_8UC4, cv::Scalar(0)), out);
    FAIL();
  } catch (const Error& err) {
    EXPECT_THAT(err.what(), ::testing::HasSubstr("expected an 8-bit gray or BGR image"));
  }
}

TEST(ClassicalEnhancers, BuffersAreReusedBetweenFrames) {
  const auto e = make_enhancer("clahe");
  EnhanceOutput out;
  e->apply(dark_gray(), out);
  const uint8_t* first = out.gray.data;
  out = EnhanceOutput{};
  e->apply(dark_gray(), out);
  EXPECT_EQ(out.gray.data, first);
}
