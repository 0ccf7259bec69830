#include <gtest/gtest.h>

#include <cmath>

#include <opencv2/core.hpp>

#include "common/error.h"
#include "sim/sensor_model.h"
#include "sim/simulator.h"

using namespace darkslam;
using namespace darkslam::sim;

namespace {

const cv::Size kSize(320, 240);

cv::Mat constant_signal(double electrons) { return cv::Mat(kSize, CV_32FC1, cv::Scalar(electrons)); }

struct MeanStd {
  double mean, std;
};
MeanStd mean_std(const cv::Mat& image) {
  cv::Scalar m, s;
  cv::meanStdDev(image, m, s);
  return {m[0], s[0]};
}

SensorParams noise_free() {
  SensorParams p;
  p.noise = false;
  return p;
}

}  // namespace

TEST(SensorModel, NoiseFreeValueIsElectronsOverK) {
  const SensorModel model(noise_free(), 1, kSize);
  const double K = 10000.0 / 255.0;
  for (double dn : {0.0, 1.0, 12.0, 100.0, 254.0}) {
    const cv::Mat out = model.expose(constant_signal(dn * K), 0);
    EXPECT_EQ(out.at<uint8_t>(10, 10), static_cast<uint8_t>(dn)) << dn;
  }
}

TEST(SensorModel, FullWellSaturatesAt255) {
  const SensorModel model({}, 1, kSize);
  const cv::Mat out = model.expose(constant_signal(3e4), 0);
  EXPECT_GE(mean_std(out).mean, 254.5);
}

// The photon-transfer curve of a shot-noise-limited sensor: variance in DN^2 grows with the
// mean in DN with slope 1/K (plus read and quantization noise as the intercept).
TEST(SensorModel, PhotonTransferSlopeIsOneOverK) {
  for (double gain_db : {0.0, 12.0}) {
    SensorParams p;
    p.gain_db = gain_db;
    const SensorModel model(p, 2, kSize);
    std::vector<double> means, variances;
    for (double dn : {20.0, 50.0, 90.0, 130.0, 170.0, 210.0}) {
      const MeanStd ms = mean_std(model.expose(constant_signal(dn * p.electrons_per_dn()), 0));
      means.push_back(ms.mean);
      variances.push_back(ms.std * ms.std);
    }
    // Least-squares slope.
    double mx = 0, my = 0;
    for (size_t i = 0; i < means.size(); ++i) mx += means[i], my += variances[i];
    mx /= means.size(), my /= means.size();
    double sxy = 0, sxx = 0;
    for (size_t i = 0; i < means.size(); ++i) sxy += (means[i] - mx) * (variances[i] - my), sxx += (means[i] - mx) * (means[i] - mx);
    EXPECT_NEAR(sxy / sxx, 1.0 / p.electrons_per_dn(), 0.03 / p.electrons_per_dn()) << "gain " << gain_db << " dB";
  }
}

TEST(SensorModel, GainIsAppliedBeforeQuantization) {
  // 6.02 dB doubles the amplitude: the mean DN doubles and so does the shot noise in DN.
  SensorParams p0, p6;
  p0.read_noise_e = 0;
  p6 = p0;
  p6.gain_db = 20.0 * std::log10(2.0);
  const cv::Mat signal = constant_signal(2000.0);
  const MeanStd a = mean_std(SensorModel(p0, 3, kSize).expose(signal, 0));
  const MeanStd b = mean_std(SensorModel(p6, 3, kSize).expose(signal, 0));
  EXPECT_NEAR(b.mean / a.mean, 2.0, 0.01);
  // Variances without the quantization noise (1/12 DN^2, Sheppard's correction) quadruple.
  EXPECT_NEAR((b.std * b.std - 1.0 / 12) / (a.std * a.std - 1.0 / 12), 4.0, 0.2);
  EXPECT_NEAR(p6.electrons_per_dn(), p0.electrons_per_dn() / 2.0, 1e-9);
}

TEST(SensorModel, ReadNoiseAloneGivesItsRmsInDn) {
  SensorParams p;
  p.read_noise_e = 200.0;
  // A 2000 e- pedestal keeps the clip at 0 away; its shot noise (44.7 e-) adds in quadrature.
  const MeanStd ms = mean_std(SensorModel(p, 4, kSize).expose(constant_signal(2000.0), 0));
  const double expected = std::sqrt(200.0 * 200.0 + 2000.0) / p.electrons_per_dn();
  EXPECT_NEAR(ms.std, expected, 0.03 * expected);
}

TEST(SensorModel, DarkCurrentAccumulatesOverTheExposureTime) {
  SensorParams p = noise_free();
  p.dark_current_e_per_s = 2000.0;
  p.exposure_time_s = 0.1;  // 200 e- = 5.1 DN
  const MeanStd ms = mean_std(SensorModel(p, 5, kSize).expose(constant_signal(0.0), 0));
  EXPECT_EQ(ms.mean, 5.0);  // round(5.1)
  p.noise = true;
  const MeanStd noisy = mean_std(SensorModel(p, 5, kSize).expose(constant_signal(0.0), 0));
  EXPECT_NEAR(noisy.mean, 200.0 / p.electrons_per_dn(), 0.05);
}

TEST(SensorModel, FixedPatternNoiseIsTheSameEveryFrameAndHasItsRms) {
  SensorParams dsnu = noise_free();
  dsnu.dsnu_e = 400.0;  // 10.2 DN rms
  const SensorModel a(dsnu, 6, kSize);
  const cv::Mat f0 = a.expose(constant_signal(4000.0), 0);
  const cv::Mat f1 = a.expose(constant_signal(4000.0), 1);
  EXPECT_EQ(cv::norm(f0, f1, cv::NORM_INF), 0.0);
  EXPECT_NEAR(mean_std(f0).std, 400.0 / dsnu.electrons_per_dn(), 0.3);

  SensorParams prnu = noise_free();
  prnu.prnu = 0.02;  // of 8000 e-: 160 e- = 4.08 DN rms
  const SensorModel b(prnu, 6, kSize);
  const cv::Mat g0 = b.expose(constant_signal(8000.0), 0);
  EXPECT_EQ(cv::norm(g0, b.expose(constant_signal(8000.0), 5), cv::NORM_INF), 0.0);
  EXPECT_NEAR(mean_std(g0).std, 160.0 / prnu.electrons_per_dn(), 0.15);
  // A different seed is a different sensor.
  EXPECT_GT(cv::norm(g0, SensorModel(prnu, 7, kSize).expose(constant_signal(8000.0), 0), cv::NORM_L1), 0.0);
}

TEST(SensorModel, RowNoiseIsSharedAlongARowAndChangesEveryFrame) {
  SensorParams p;
  p.read_noise_e = 0;
  p.row_noise_e = 200.0;  // 5.1 DN rms per row
  const SensorModel model(p, 8, kSize);
  auto row_means = [&](uint64_t frame) {
    cv::Mat out, m;
    model.expose(constant_signal(2000.0), frame).convertTo(out, CV_64F);
    cv::reduce(out, m, 1, cv::REDUCE_AVG);
    return m;
  };
  const cv::Mat r0 = row_means(0), r1 = row_means(1);
  cv::Scalar mean, sd;
  cv::meanStdDev(r0, mean, sd);
  EXPECT_NEAR(sd[0], 200.0 / p.electrons_per_dn(), 0.6);  // 240 rows: ~5% sampling error
  EXPECT_GT(cv::norm(r0, r1, cv::NORM_L1) / r0.rows, 2.0);
}

TEST(SensorModel, GammaEncodesTheOutput) {
  SensorParams p = noise_free();
  p.gamma = 2.2;
  const SensorModel model(p, 1, kSize);
  const cv::Mat out = model.expose(constant_signal(64 * p.electrons_per_dn()), 0);
  EXPECT_EQ(out.at<uint8_t>(0, 0), static_cast<uint8_t>(std::lround(255 * std::pow(64 / 255.0, 1 / 2.2))));
}

TEST(SensorModel, SameSeedSameImageOtherSeedOrFrameOther) {
  const cv::Mat signal = constant_signal(500.0);
  const SensorModel a({}, 42, kSize), b({}, 42, kSize), c({}, 43, kSize);
  const cv::Mat x = a.expose(signal, 3);
  EXPECT_EQ(cv::norm(x, b.expose(signal, 3), cv::NORM_INF), 0.0);
  EXPECT_GT(cv::norm(x, c.expose(signal, 3), cv::NORM_L1), 0.0);
  EXPECT_GT(cv::norm(x, a.expose(signal, 4), cv::NORM_L1), 0.0);
}

TEST(SensorModel, RejectsOutOfRangeParametersAndWrongInput) {
  auto rejects = [](auto change, const std::string& needle) {
    SensorParams p;
    change(p);
    try {
      SensorModel model(p, 1, kSize);
      ADD_FAILURE() << "accepted; expected an error containing " << needle;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
  };
  rejects([](SensorParams& p) { p.full_well_e = 0; }, "full well");
  rejects([](SensorParams& p) { p.read_noise_e = -1; }, "read noise");
  rejects([](SensorParams& p) { p.gain_db = -3; }, "gain");
  rejects([](SensorParams& p) { p.prnu = 1.5; }, "PRNU");
  rejects([](SensorParams& p) { p.gamma = 0; }, "gamma");
  rejects([](SensorParams& p) { p.dark_current_e_per_s = NAN; }, "dark current");
  const SensorModel model({}, 1, kSize);
  EXPECT_THROW(model.expose(cv::Mat(10, 10, CV_32FC1, cv::Scalar(1)), 0), Error);
  EXPECT_THROW(model.expose(cv::Mat(kSize, CV_8UC1, cv::Scalar(1)), 0), Error);
  EXPECT_THROW(sensor_preset("dusk"), Error);
}

TEST(SensorModel, PresetsAreTheBenchmarkLevels) {
  EXPECT_EQ(sensor_preset("shaded").exposure, 0.45);
  EXPECT_EQ(sensor_preset("semidark").exposure, 0.25);
  EXPECT_EQ(sensor_preset("dark").exposure, 0.12);
  EXPECT_EQ(sensor_preset("extreme").exposure, 0.05);
  for (const auto& p : sensor_presets()) {
    EXPECT_EQ(p.sensor.full_well_e, 10000.0);
    EXPECT_EQ(p.sensor.read_noise_e, 3.0);
    EXPECT_EQ(p.sensor.gain_db, 0.0);
    EXPECT_EQ(p.sensor.gamma, 1.0);
  }
}

TEST(Linearize, DecodesSrgb) {
  cv::Mat gray(1, 3, CV_8UC1);
  gray.at<uint8_t>(0) = 0, gray.at<uint8_t>(1) = 10, gray.at<uint8_t>(2) = 200;
  const cv::Mat lin = linearize(gray);
  EXPECT_FLOAT_EQ(lin.at<float>(0), 0.0f);
  EXPECT_NEAR(lin.at<float>(1), 10 / 255.0 / 12.92, 1e-7);
  EXPECT_NEAR(lin.at<float>(2), std::pow((200 / 255.0 + 0.055) / 1.055, 2.4), 1e-6);
}
