// "auto": one front end for every light level. Per frame it measures the light (light.h) and
// applies what that frame needs. A frame whose mean brightness is at least `lit` is well lit
// and passes unchanged; below, the correction fades in, fully from lit / 2 down:
//   gain   g = clamp(white * 255 / p99.5, 1, max_gain): the scene's bright end to `white`;
//   curve  out = 255 (g in / 255)^(1 / gamma), gamma = clamp(log m / log target, 1, max_gamma),
//          m = g mean / 255: the mean brightness to `target`. For a shot-noise-limited frame a
//          gamma near 2 is also the variance-stabilizing (Anscombe) transform, so one FAST
//          threshold fits dark and bright parts alike;
//   denoise where the noise after gain and curve (the sensor model pushed through the curve's
//          slope at the mean) exceeds `min_noise` levels: an edge-preserving bilateral filter
//          with range sigma = strength x that noise; its weighted averages are rounded once,
//          at the output's resolution, so the sub-level detail of a quantized dark frame is
//          averaged out of it, not rounded away.
// A frame that needs neither gain nor curve (well lit) passes unchanged. The parameters follow
// the light through a first-order filter with time constant `tau` (seconds, from the frame
// timestamps) and jump at once when the wanted gain changes by more than `snap` times (the
// light switched); a frame without signal (black) keeps them.
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>

#include "enhance/light.h"
#include "enhance/methods.h"

namespace darkslam::enhance {

namespace {

class AutoEnhancer : public Enhancer {
 public:
  explicit AutoEnhancer(const AutoOptions& o) : o_(o), lut_u8_(1, 256, CV_8U) {}

  std::string spec() const override {
    return "auto:lit=" + format_number(o_.lit) + ",target=" + format_number(o_.target) + ",white=" + format_number(o_.white) +
           ",max_gain=" + format_number(o_.max_gain) + ",max_gamma=" + format_number(o_.max_gamma) +
           ",tau=" + format_number(o_.tau_s) + ",snap=" + format_number(o_.snap) + ",denoise=" + o_.denoise +
           ",strength=" + format_number(o_.strength) + ",min_noise=" + format_number(o_.min_noise) +
           ",fps=" + format_number(o_.fps);
  }

  void reset() override { have_state_ = false; }

  void apply(const cv::Mat& in, EnhanceOutput& out) override {
    // Without timestamps the frames are taken as `fps` apart.
    apply_at(in, next_t_ns_, out);
    next_t_ns_ += static_cast<int64_t>(std::llround(1e9 / o_.fps));
  }

  void apply_at(const cv::Mat& in, int64_t t_ns, EnhanceOutput& out) override {
    check_input(in, "auto");
    const cv::Mat& gray = gray_of(in, gray_in_);
    const LightEstimate e = estimate_light(gray, 2);
    follow(e, t_ns);
    out.color = cv::Mat();
    out.light.exposure_dn = e.mean_dn;
    out.light.noise_dn = e.noise_dn;
    out.light.gain = gain_;
    out.light.gamma = gamma_;
    if (gain_ <= 1.0 + 1e-6 && gamma_ <= 1.0 + 1e-6) {  // well lit: nothing to do
      gray.copyTo(result_);
      out.gray = result_;
      return;
    }
    build_curve();
    if (o_.denoise == "bilateral" && noise_out_ > o_.min_noise) {
      // The curve's 8-bit result is posterized (a dark frame has few input levels) but the
      // filter's weighted averages are computed in float and rounded once, at the output's
      // resolution: the sub-level detail survives as it would in a float pipeline.
      cv::LUT(gray, lut_u8_, curved_);
      cv::bilateralFilter(curved_, result_, 5, o_.strength * noise_out_, 1.5);
    } else {
      cv::LUT(gray, lut_u8_, result_);
    }
    out.gray = result_;
  }

 private:
  // The gain and curve this frame asks for, then the smoothed parameters.
  void follow(const LightEstimate& e, int64_t t_ns) {
    if (e.white_dn < 1.0) return;  // no signal: keep what the light last called for
    // How much of the correction this frame gets: none from `lit` up, all from lit / 2 down.
    const double mean = e.mean_dn / 255.0;
    const double share = o_.lit > 0 ? std::clamp((o_.lit - mean) / (0.5 * o_.lit), 0.0, 1.0) : 0.0;
    const double full_gain = std::clamp(o_.white * 255.0 / e.white_dn, 1.0, o_.max_gain);
    const double gain = std::pow(full_gain, share);
    const double m = std::min(1.0, gain * mean);
    double gamma = 1.0;
    if (m > 0 && m < o_.target) gamma = 1.0 + share * (std::clamp(std::log(m) / std::log(o_.target), 1.0, o_.max_gamma) - 1.0);
    const double dt_s = have_state_ ? std::max(0.0, static_cast<double>(t_ns - last_t_ns_) * 1e-9) : 0.0;
    const bool jump = !have_state_ || o_.tau_s <= 0 || std::fabs(std::log(gain / gain_)) > std::log(o_.snap);
    const double a = jump ? 1.0 : 1.0 - std::exp(-dt_s / o_.tau_s);
    gain_ = std::exp(std::log(gain_) + a * (std::log(gain) - std::log(gain_)));
    gamma_ += a * (gamma - gamma_);
    // Noise after the curve at the mean: slope of 255 (g x / 255)^(1 / gamma) times the input noise.
    const double u = std::clamp(gain_ * e.mean_dn / 255.0, 1e-4, 1.0);
    const double noise = gain_ / gamma_ * std::pow(u, 1.0 / gamma_ - 1.0) * e.noise_dn;
    noise_out_ = jump ? noise : noise_out_ + a * (noise - noise_out_);
    have_state_ = true;
    last_t_ns_ = t_ns;
  }

  void build_curve() {
    if (gain_ == lut_gain_ && gamma_ == lut_gamma_) return;
    for (int v = 0; v < 256; ++v) {
      lut_u8_.at<uint8_t>(v) = cv::saturate_cast<uint8_t>(255.0 * std::pow(std::min(1.0, gain_ * v / 255.0), 1.0 / gamma_));
    }
    lut_gain_ = gain_, lut_gamma_ = gamma_;
  }

  AutoOptions o_;
  bool have_state_ = false;
  int64_t last_t_ns_ = 0, next_t_ns_ = 0;
  double gain_ = 1.0, gamma_ = 1.0, noise_out_ = 0.0;
  double lut_gain_ = -1, lut_gamma_ = -1;
  cv::Mat lut_u8_;
  cv::Mat gray_in_, curved_, result_;
};

}  // namespace

std::unique_ptr<Enhancer> make_auto(const AutoOptions& options) { return std::make_unique<AutoEnhancer>(options); }

}  // namespace darkslam::enhance
