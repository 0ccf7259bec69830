// The learned enhancers (Zero-DCE, Zero-DCE++, SCI), implemented from their papers and the
// notes in ../shared/README.md on top of nn.h. Internal to the module; make_enhancer() wraps
// them. Inputs are u8 / 255 in RGB order (gray: R = G = B), outputs RGB in [0, 1].
#pragma once

#include <opencv2/core/mat.hpp>

#include <memory>
#include <string>

#include "enhance/nn.h"
#include "enhance/weights.h"

namespace darkslam::enhance {

// How the float result becomes 8-bit, as each model's reference code does it.
enum class Rounding {
  Nearest,  // floor(clip(y * 255 + 0.5, 0, 255)) (torchvision save_image)
  Truncate  // floor(clip(y * 255, 0, 255)) (numpy astype(uint8))
};

// Where a model's rows go: an 8-bit BGR image (rounded) and/or float RGB (HWC, unclamped).
struct OutputRows {
  cv::Mat* bgr8 = nullptr;
  cv::Mat* rgb32 = nullptr;
  Rounding rounding = Rounding::Nearest;
  // Allocates the images (a no-op when they already have this size).
  void prepare(int height, int width) const;
  // Row y of the result, channel by channel.
  void put(int y, const float* r, const float* g, const float* b, int width) const;
};

class LearnedModel {
 public:
  virtual ~LearnedModel() = default;
  virtual std::string spec() const = 0;
  virtual Rounding rounding() const = 0;
  // `in` is 8-bit gray or BGR; `out` images are (re)allocated to its size.
  virtual void run(const cv::Mat& in, const OutputRows& out) = 0;
};

std::unique_ptr<LearnedModel> make_zerodce(const WeightFile& weights);
// scale 0: the image's longer side / 53.3, rounded (12 at 640x480), the resolution
// darkslam train-enhancer trains at.
std::unique_ptr<LearnedModel> make_zerodcepp(const WeightFile& weights, int scale);
// A model of darkslam train-enhancer: `model` is a manifest path (ends in .json) or the name of a
// shipped model (shipped_model_path). Error naming it when it is missing or of another kind.
std::unique_ptr<LearnedModel> make_trained_curve_model(const std::string& model, int scale);
// level: easy, medium or difficult (only names the spec; the weights decide).
std::unique_ptr<LearnedModel> make_sci(const WeightFile& weights, const std::string& level);

namespace detail {
// u8 -> float32 exactly as numpy's u8 / 255.0 cast to float32.
const float* unit_lut();
// The input as 1 (gray) or 3 (RGB) planes of u8 / 255.
void load_input(const cv::Mat& in, nn::FeatureMap& x);
// Conv2d named `prefix` (prefix.weight [cout][cin][k][k], prefix.bias [cout]).
nn::Conv load_conv(const WeightFile& w, const std::string& prefix, int cin, int cout, int k);
}  // namespace detail

}  // namespace darkslam::enhance
