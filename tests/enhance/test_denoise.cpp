#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>
#include <opencv2/photo.hpp>
#include <opencv2/ximgproc/edge_filter.hpp>

#include <random>

#include "enhance/enhancer.h"

using namespace darkslam::enhance;

namespace {

// A flat gray patch with a bright square, plus Gaussian noise (seeded).
cv::Mat noisy_frame(unsigned seed, double sigma = 8.0) {
  cv::Mat clean(40, 48, CV_8UC1, cv::Scalar(60));
  cv::rectangle(clean, {12, 10}, {30, 28}, cv::Scalar(160), cv::FILLED);
  cv::Mat noise(clean.size(), CV_32F);
  cv::RNG rng(seed);
  rng.fill(noise, cv::RNG::NORMAL, 0.0, sigma);
  cv::Mat f;
  clean.convertTo(f, CV_32F);
  f += noise;
  cv::Mat out;
  f.convertTo(out, CV_8U);
  return out;
}

double noise_in_flat_area(const cv::Mat& m) {
  cv::Scalar mean, dev;
  cv::meanStdDev(m(cv::Rect(34, 2, 12, 30)), mean, dev);
  return dev[0];
}

}  // namespace

TEST(Denoise, PostFiltersAreOpenCVsOnTheGrayResult) {
  const cv::Mat in = noisy_frame(1);
  cv::Mat gamma_out, expected;
  EnhanceOutput out;
  make_enhancer("gamma:2")->apply(in, out);
  out.gray.copyTo(gamma_out);

  make_enhancer("gamma:2+denoise=bilateral")->apply(in, out);
  cv::bilateralFilter(gamma_out, expected, 5, 20, 3);
  EXPECT_EQ(cv::norm(out.gray, expected, cv::NORM_INF), 0);

  make_enhancer("gamma:2+denoise=guided,radius=3,eps=50")->apply(in, out);
  cv::ximgproc::guidedFilter(gamma_out, gamma_out, expected, 3, 50);
  EXPECT_EQ(cv::norm(out.gray, expected, cv::NORM_INF), 0);

  make_enhancer("gamma:2+denoise=nlm,h=9")->apply(in, out);
  cv::fastNlMeansDenoising(gamma_out, expected, 9, 7, 21);
  EXPECT_EQ(cv::norm(out.gray, expected, cv::NORM_INF), 0);
  EXPECT_LT(noise_in_flat_area(out.gray), 0.5 * noise_in_flat_area(gamma_out));
}

TEST(Denoise, PreFiltersRunOnTheInput) {
  const cv::Mat in = noisy_frame(2);
  cv::Mat filtered, expected;
  cv::bilateralFilter(in, filtered, 5, 20, 3);
  cv::equalizeHist(filtered, expected);
  EnhanceOutput out;
  make_enhancer("hist+denoise=bilateral,at=pre")->apply(in, out);
  EXPECT_EQ(cv::norm(out.gray, expected, cv::NORM_INF), 0);
}

TEST(Denoise, TemporalAveragesStaticFramesAndResets) {
  const auto e = make_enhancer("none+denoise=temporal,alpha=0.2,threshold=40");
  EnhanceOutput out;
  const cv::Mat first = noisy_frame(100);
  e->apply(first, out);
  EXPECT_EQ(cv::norm(out.gray, first, cv::NORM_INF), 0);  // nothing to average yet
  for (unsigned i = 1; i < 30; ++i) e->apply(noisy_frame(100 + i), out);
  const double single = noise_in_flat_area(noisy_frame(200));
  EXPECT_LT(noise_in_flat_area(out.gray), 0.5 * single);

  // A change larger than the threshold is taken at once (no ghosting).
  cv::Mat moved(40, 48, CV_8UC1, cv::Scalar(250));
  e->apply(moved, out);
  EXPECT_EQ(cv::norm(out.gray, moved, cv::NORM_INF), 0);

  e->apply(noisy_frame(300), out);
  e->reset();
  const cv::Mat after_reset = noisy_frame(301);
  e->apply(after_reset, out);
  EXPECT_EQ(cv::norm(out.gray, after_reset, cv::NORM_INF), 0);
}

TEST(Denoise, ColourResultIsDroppedAfterPostDenoising) {
  cv::Mat bgr;
  cv::cvtColor(noisy_frame(5), bgr, cv::COLOR_GRAY2BGR);
  EnhanceOutput out;
  make_enhancer("none+denoise=bilateral,at=pre")->apply(bgr, out);
  EXPECT_EQ(out.gray.type(), CV_8UC1);
  make_enhancer("clahe+denoise=temporal")->apply(bgr, out);
  EXPECT_TRUE(out.color.empty());
  EXPECT_EQ(out.gray.size(), bgr.size());
}
