#include "feature/orb_descriptor.h"

#include <cmath>
#include <numbers>
#include <random>

namespace darkslam::feature {

namespace {

// Gaussian samples from a fixed-seed mt19937 through Box-Muller, so the pattern does not depend
// on the standard library's normal_distribution.
class PatternSampler {
 public:
  explicit PatternSampler(uint32_t seed) : rng_(seed) {}
  int next(double sigma, int limit) {
    for (;;) {
      const double u1 = (static_cast<double>(rng_()) + 1.0) / 4294967297.0;
      const double u2 = static_cast<double>(rng_()) / 4294967296.0;
      const double g = std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * std::numbers::pi * u2);
      const long v = std::lround(g * sigma);
      if (v >= -limit && v <= limit) return static_cast<int>(v);
    }
  }

 private:
  std::mt19937 rng_;
};

std::array<int8_t, 4 * 256> make_pattern() {
  constexpr int kLimit = 13;
  constexpr double kSigma = kOrbPatchSize / 5.0;
  PatternSampler sampler(0x0DA4C5u);
  std::array<int8_t, 4 * 256> pattern{};
  for (int i = 0; i < 256; ++i) {
    for (;;) {
      int p[4];
      for (int& c : p) c = sampler.next(kSigma, kLimit);
      if (p[0] == p[2] && p[1] == p[3]) continue;  // a point compared with itself carries no bit
      for (int k = 0; k < 4; ++k) pattern[4 * i + k] = static_cast<int8_t>(p[k]);
      break;
    }
  }
  return pattern;
}

std::array<int, kOrbHalfPatch + 1> make_disc() {
  std::array<int, kOrbHalfPatch + 1> u_max{};
  for (int v = 0; v <= kOrbHalfPatch; ++v) {
    u_max[v] = static_cast<int>(std::floor(std::sqrt(kOrbHalfPatch * kOrbHalfPatch - v * v) + 0.5));
  }
  return u_max;
}

}  // namespace

const std::array<int8_t, 4 * 256>& brief_pattern() {
  static const std::array<int8_t, 4 * 256> pattern = make_pattern();
  return pattern;
}

const std::array<int, kOrbHalfPatch + 1>& orientation_disc() {
  static const std::array<int, kOrbHalfPatch + 1> disc = make_disc();
  return disc;
}

float intensity_centroid_angle(const cv::Mat& image, cv::Point pt) {
  const auto& u_max = orientation_disc();
  const uchar* center = image.ptr<uchar>(pt.y) + pt.x;
  const int step = static_cast<int>(image.step1());
  int m10 = 0, m01 = 0;
  for (int u = -kOrbHalfPatch; u <= kOrbHalfPatch; ++u) m10 += u * center[u];
  for (int v = 1; v <= kOrbHalfPatch; ++v) {
    // Rows +v and -v together: their sum weighs m10, their difference weighs m01.
    const uchar* below = center + v * step;
    const uchar* above = center - v * step;
    int row_diff = 0;
    for (int u = -u_max[v]; u <= u_max[v]; ++u) {
      const int b = below[u], a = above[u];
      row_diff += b - a;
      m10 += u * (b + a);
    }
    m01 += v * row_diff;
  }
  float angle = static_cast<float>(std::atan2(static_cast<double>(m01), static_cast<double>(m10)) * 180.0 /
                                   std::numbers::pi);
  if (angle < 0) angle += 360.0f;
  if (angle >= 360.0f) angle -= 360.0f;
  return angle;
}

void steered_brief(const cv::Mat& smoothed, const std::vector<cv::KeyPoint>& keypoints, cv::Mat& out) {
  CV_Assert(smoothed.type() == CV_8UC1 && out.type() == CV_8UC1 && out.cols == kOrbDescriptorBytes &&
            out.rows == static_cast<int>(keypoints.size()));
  const auto& pattern = brief_pattern();
  const int step = static_cast<int>(smoothed.step1());
  for (size_t k = 0; k < keypoints.size(); ++k) {
    const cv::KeyPoint& kp = keypoints[k];
    const double theta = kp.angle * std::numbers::pi / 180.0;
    const float c = static_cast<float>(std::cos(theta)), s = static_cast<float>(std::sin(theta));
    const uchar* center = smoothed.ptr<uchar>(cvRound(kp.pt.y)) + cvRound(kp.pt.x);
    auto sample = [&](int x, int y) {
      return center[cvRound(x * s + y * c) * step + cvRound(x * c - y * s)];
    };
    uchar* row = out.ptr<uchar>(static_cast<int>(k));
    const int8_t* p = pattern.data();
    for (int b = 0; b < kOrbDescriptorBytes; ++b) {
      int byte = 0;
      for (int j = 0; j < 8; ++j, p += 4) {
        byte |= static_cast<int>(sample(p[0], p[1]) < sample(p[2], p[3])) << j;
      }
      row[b] = static_cast<uchar>(byte);
    }
  }
}

}  // namespace darkslam::feature
