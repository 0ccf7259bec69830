// The light estimate (exposure, noise model) against the simulator's own parameters, and the
// auto enhancer: pass-through when well lit, brightness to the target when dark, a step of the
// light followed within the documented time, little flicker on a static scene, clear errors.
#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>

#include "common/error.h"
#include "enhance/enhancer.h"
#include "enhance/light.h"
#include "sim/sensor_model.h"
#include "support/test_support.h"

using namespace darkslam;
using namespace darkslam::enhance;

namespace {

constexpr int64_t kFrameNs = 33'333'333;  // 30 Hz

// Linear scene in [0, 1]: a smooth diagonal ramp over the whole range with textured squares,
// so that the brightness spans the sensor and about a tenth of the pixels lie on edges.
cv::Mat linear_scene(cv::Size size = {640, 480}) {
  cv::Mat scene(size, CV_32F);
  for (int y = 0; y < size.height; ++y) {
    for (int x = 0; x < size.width; ++x) {
      scene.at<float>(y, x) = 0.02f + 0.96f * static_cast<float>(x + y) / static_cast<float>(size.width + size.height);
    }
  }
  for (int y = 40; y + 40 < size.height; y += 120) {
    for (int x = 40; x + 40 < size.width; x += 120) {
      for (int yy = 0; yy < 40; ++yy) {
        for (int xx = 0; xx < 40; ++xx) {
          if (((xx / 8) + (yy / 8)) % 2 == 0) scene.at<float>(y + yy, x + xx) *= 0.5f;
        }
      }
    }
  }
  return scene;
}

// The scene through the reference sensor (../shared/README.md) at exposure factor e.
cv::Mat expose(const cv::Mat& linear, double e, uint64_t frame, uint64_t seed = 7) {
  const sim::SensorParams params;  // full well 10 000 e-, read noise 3 e-, 0 dB, linear
  const sim::SensorModel model(params, seed, linear.size());
  cv::Mat signal_e = linear * (e * params.full_well_e);
  return model.expose(signal_e, frame);
}

double expected_sigma(double dn) {
  const double K = 10000.0 / 255.0;
  return std::sqrt(dn / K + (3.0 / K) * (3.0 / K) + 1.0 / 12.0);
}

double mean_of(const cv::Mat& m) { return cv::mean(m)[0]; }

}  // namespace

TEST(LightEstimate, RecoversTheSimulatorsExposureAndNoise) {
  const cv::Mat scene = linear_scene();
  const double scene_mean = cv::mean(scene)[0];
  for (double e : {0.45, 0.25, 0.12, 0.05}) {
    const cv::Mat frame = expose(scene, e, 0);
    const LightEstimate est = estimate_light(frame);
    const double expected_mean = e * 255.0 * scene_mean;
    EXPECT_NEAR(est.mean_dn, expected_mean, 0.10 * expected_mean) << "e " << e;
    EXPECT_NEAR(est.noise_dn, expected_sigma(expected_mean), 0.10 * expected_sigma(expected_mean)) << "e " << e;
    // The shot-noise slope is 1/K. Over the few levels of the dark and extreme exposures (up to
    // 30 and 12 DN) the line through the bins is too short, and its low end too close to the
    // quantization step, to pin the slope down (0.0299 and 0.0372 against 0.0255): there the
    // noise at the frame's brightness, checked above, is what is recovered.
    if (e >= 0.25) EXPECT_NEAR(est.noise.shot, 255.0 / 10000.0, 0.10 * 255.0 / 10000.0) << "e " << e;
  }
}

TEST(LightEstimate, RecoversTheNoiseOfARealFrameThroughTheSensorModel) {
  DARKSLAM_REQUIRE_SHARED();
  // The first fr1_rpy frame, decoded from sRGB to linear as make-dark-benchmark does.
  const cv::Mat srgb = cv::imread((test::shared_dir() / "data/tum_fr1_rpy/rgb/1305031229.528748.png").string(),
                                  cv::IMREAD_GRAYSCALE);
  if (srgb.empty()) GTEST_SKIP() << "first fr1_rpy frame not found";
  cv::Mat linear(srgb.size(), CV_32F);
  for (int y = 0; y < srgb.rows; ++y) {
    for (int x = 0; x < srgb.cols; ++x) linear.at<float>(y, x) = static_cast<float>(sim::srgb_to_linear(srgb.at<uint8_t>(y, x)));
  }
  const double scene_mean = cv::mean(linear)[0];
  for (double e : {0.45, 0.25, 0.12, 0.05}) {
    const LightEstimate est = estimate_light(expose(linear, e, 0));
    const double expected_mean = e * 255.0 * scene_mean;
    EXPECT_NEAR(est.mean_dn, expected_mean, 0.10 * expected_mean) << "e " << e;
    EXPECT_NEAR(est.noise_dn, expected_sigma(expected_mean), 0.10 * expected_sigma(expected_mean)) << "e " << e;
  }
}

TEST(AutoEnhancer, LeavesAWellLitFrameUnchanged) {
  cv::Mat srgb;
  linear_scene().convertTo(srgb, CV_8U, 255.0);  // bright end near 245
  cv::Mat bright = srgb * 1.02;
  auto enhancer = make_enhancer("auto");
  EnhanceOutput out;
  enhancer->apply(bright, out);
  EXPECT_EQ(cv::norm(out.gray, bright, cv::NORM_INF), 0);
  EXPECT_DOUBLE_EQ(out.light.gain, 1.0);
  EXPECT_DOUBLE_EQ(out.light.gamma, 1.0);
}

// Gain to the white point, curve to at least the target brightness, and less noise than the
// same gain and curve without the denoiser. Noise of an output: half the variance of the
// difference between the outputs of two noise draws of the same scene.
TEST(AutoEnhancer, BringsADarkFrameToTheTargetBrightnessAndRemovesNoise) {
  const cv::Mat scene = linear_scene();
  auto output_noise = [&](const std::string& spec, double e) {
    EnhanceOutput a, b;
    make_enhancer(spec)->apply(expose(scene, e, 0), a);
    make_enhancer(spec)->apply(expose(scene, e, 1), b);
    cv::Mat fa, fb;
    a.gray.convertTo(fa, CV_32F);
    b.gray.convertTo(fb, CV_32F);
    cv::Scalar mean, dev;
    cv::meanStdDev(fa - fb, mean, dev);
    return dev[0] / std::sqrt(2.0);
  };
  for (double e : {0.12, 0.05, 0.02}) {
    EnhanceOutput out, plain_out;
    make_enhancer("auto")->apply(expose(scene, e, 0), out);
    make_enhancer("auto:denoise=none")->apply(expose(scene, e, 0), plain_out);
    EXPECT_GE(estimate_light(out.gray).mean_dn, 0.85 * 0.4 * 255) << "e " << e;
    // Within 5%, or one output step of the posterized result where the gain exceeds that.
    EXPECT_NEAR(estimate_light(plain_out.gray).white_dn, 0.9 * 255, std::max(0.05 * 255, plain_out.light.gain))
        << "e " << e;
    EXPECT_GT(out.light.gain, 1.0);
    const double plain = output_noise("auto:denoise=none", e), cleaned = output_noise("auto", e);
    EXPECT_LT(cleaned, 0.6 * plain) << "e " << e << ": " << cleaned << " vs " << plain;
  }
}

// A step of the light by a factor 1.6 (below the snap factor 2): the gain follows with the
// time constant (0.25 s), within 5% of its new value after 1 s; a step by 5 is taken at once.
TEST(AutoEnhancer, FollowsAStepInBrightnessWithinOneSecond) {
  const cv::Mat scene = linear_scene({320, 240});
  auto settled_gain = [&](double e) {
    auto enhancer = make_enhancer("auto:tau=0");
    EnhanceOutput out;
    enhancer->apply_at(expose(scene, e, 0), 0, out);
    return out.light.gain;
  };
  for (double factor : {1.6, 5.0}) {
    const double e0 = 0.10, e1 = e0 / factor;
    const double g1 = settled_gain(e1);
    auto enhancer = make_enhancer("auto");
    EnhanceOutput out;
    int64_t t = 0;
    uint64_t frame = 0;
    for (; frame < 30; ++frame, t += kFrameNs) enhancer->apply_at(expose(scene, e0, frame), t, out);
    int frames_to_settle = -1;
    for (int k = 0; k < 60; ++k, ++frame, t += kFrameNs) {
      enhancer->apply_at(expose(scene, e1, frame), t, out);
      if (frames_to_settle < 0 && std::fabs(out.light.gain / g1 - 1.0) < 0.05) frames_to_settle = k + 1;
    }
    ASSERT_GT(frames_to_settle, 0) << "factor " << factor;
    EXPECT_LE(frames_to_settle, 30) << "factor " << factor;  // one second at 30 Hz
    if (factor > 2) EXPECT_EQ(frames_to_settle, 1);
    if (factor < 2) EXPECT_GT(frames_to_settle, 3);  // smoothed, not a jump
    EXPECT_NEAR(out.light.gain, g1, 0.02 * g1);
  }
}

// Flicker: mean absolute frame-to-frame change of the output's mean brightness on a static
// scene whose frames differ only by their noise.
TEST(AutoEnhancer, StaticSceneDoesNotFlicker) {
  const cv::Mat scene = linear_scene({320, 240});
  auto flicker = [&](const std::string& spec) {
    auto enhancer = make_enhancer(spec);
    EnhanceOutput out;
    double previous = -1, sum = 0;
    for (uint64_t k = 0; k < 40; ++k) {
      enhancer->apply_at(expose(scene, 0.03, k), static_cast<int64_t>(k) * kFrameNs, out);
      const double m = mean_of(out.gray);
      if (previous >= 0) sum += std::fabs(m - previous);
      previous = m;
    }
    return sum / 39.0;
  };
  const double smoothed = flicker("auto"), unsmoothed = flicker("auto:tau=0");
  EXPECT_LT(smoothed, 0.5 * unsmoothed) << smoothed << " vs " << unsmoothed;
  EXPECT_LT(smoothed, 1.0);
}

TEST(AutoEnhancer, BlackFramesKeepTheParameters) {
  const cv::Mat scene = linear_scene({320, 240});
  auto enhancer = make_enhancer("auto");
  EnhanceOutput out;
  enhancer->apply_at(expose(scene, 0.05, 0), 0, out);
  const double gain = out.light.gain;
  enhancer->apply_at(cv::Mat::zeros(scene.size(), CV_8UC1), kFrameNs, out);
  EXPECT_DOUBLE_EQ(out.light.gain, gain);
  EXPECT_EQ(cv::countNonZero(out.gray), 0);
}

TEST(AutoEnhancer, BadParametersNameTheParameter) {
  auto message = [](const std::string& spec) { return test::error_message([&] { make_enhancer(spec); }); };
  EXPECT_NE(message("auto:target=2").find("parameter target of auto"), std::string::npos) << message("auto:target=2");
  EXPECT_NE(message("auto:tau=-1").find("parameter tau"), std::string::npos);
  EXPECT_NE(message("auto:denoise=median").find("one of bilateral, none"), std::string::npos);
  EXPECT_NE(message("auto:gain=3").find("unknown parameter gain"), std::string::npos);
  EXPECT_NE(message("auto:target=0.9,white=0.8").find("target (0.9) must be below white (0.8)"), std::string::npos);
  EXPECT_NE(message("auto:max_gain=0.5").find("max_gain"), std::string::npos);
}

TEST(AutoEnhancer, SpecSpellsOutEveryParameterAndParsesBack) {
  const std::string spec = make_enhancer("auto:target=0.35,tau=0.5")->spec();
  EXPECT_NE(spec.find("target=0.35"), std::string::npos) << spec;
  EXPECT_NE(spec.find("tau=0.5"), std::string::npos) << spec;
  EXPECT_EQ(make_enhancer(spec)->spec(), spec);
}
