// Internal to the module: the enhancer classes behind make_enhancer().
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "enhance/enhancer.h"
#include "enhance/learned.h"
#include "enhance/spec.h"

namespace darkslam::enhance {

// Error unless `in` is a non-empty CV_8UC1 or CV_8UC3 image.
void check_input(const cv::Mat& in, const std::string& spec);
// `in` as gray: itself, or converted (Y = 0.299 R + 0.587 G + 0.114 B) into `buffer`.
const cv::Mat& gray_of(const cv::Mat& in, cv::Mat& buffer);

std::unique_ptr<Enhancer> make_none();
std::unique_ptr<Enhancer> make_gamma(double g);
std::unique_ptr<Enhancer> make_hist();
std::unique_ptr<Enhancer> make_clahe(double clip, int tiles);
// "auto" (auto_enhance.cpp): gain, tone curve and denoising chosen per frame from its light.
struct AutoOptions {
  // Mean brightness (fraction of 255) from which a frame is left alone. ORB-SLAM2's fixed FAST
  // thresholds keep their corners down to about 25 DN (docs/benchmarks.md, "The benchmark
  // levels without enhancement"); twice that leaves a margin.
  double lit = 0.2;
  double target = 0.4;     // mean output brightness the curve aims for, fraction of 255
  double white = 0.9;      // where the scene's 99.5th percentile goes, fraction of 255
  double max_gain = 64;    // brightness gain at most
  double max_gamma = 2.5;  // curve exponent at most
  double tau_s = 0.25;     // time constant of the parameters [s]; 0: per frame, unsmoothed
  double snap = 2;         // a wanted gain this many times off the current one is taken at once
  std::string denoise = "bilateral";  // or none
  double strength = 2.5;   // bilateral range sigma in units of the output noise
  double min_noise = 2;    // output noise [levels] below which nothing is denoised
  double fps = 30;         // frame rate assumed when frames come without timestamps
};
std::unique_ptr<Enhancer> make_auto(const AutoOptions& options);
// A learned model: colour result, gray = Y of it.
std::unique_ptr<Enhancer> make_learned(std::unique_ptr<LearnedModel> model);

struct OnnxOptions {
  std::string path;
  std::string preset = "none";
  double in_lo = 0.0, in_hi = 1.0;    // value range the network takes
  double out_lo = 0.0, out_hi = 1.0;  // value range it returns
  bool rgb = true;                     // channel order of both tensors
  std::string pad = "none";            // none | up (to a multiple) | plus (h / n + 1) * n
  int pad_to = 16;
  Rounding rounding = Rounding::Truncate;
};
std::unique_ptr<Enhancer> make_onnx(const OnnxOptions& options);
// Parses "lo..hi" ("0..1", "-1..1"); Error naming the parameter otherwise.
void parse_range(const std::string& text, const std::string& what, double& lo, double& hi);
// The padded size of one dimension under a padding rule.
int padded_size(int size, const std::string& rule, int multiple);

// Denoising filters, before (at=pre, on the input) or after (at=post, on the gray result).
class Denoiser {
 public:
  virtual ~Denoiser() = default;
  virtual std::string spec() const = 0;  // "denoise=bilateral,d=5,...,at=post"
  virtual void apply(const cv::Mat& in, cv::Mat& out) = 0;
  virtual void reset() {}
  bool pre() const { return pre_; }

 protected:
  bool pre_ = false;
};
std::unique_ptr<Denoiser> make_denoiser(ParamReader& params, const std::string& kind);
// `inner` followed (or preceded) by the denoisers.
std::unique_ptr<Enhancer> make_denoised(std::unique_ptr<Enhancer> inner, std::vector<std::unique_ptr<Denoiser>> denoisers);

// Parameters and defaults of the denoisers, for list_methods().
std::vector<MethodInfo> denoiser_infos();

}  // namespace darkslam::enhance
