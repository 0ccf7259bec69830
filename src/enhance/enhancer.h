// The low-light enhancement stage: between the image source and ORB extraction (paper, Fig. 2).
//
// A method is chosen by a spec string "NAME[:ARGS][+denoise=D...]", e.g. "none", "gamma:2",
// "hist", "clahe:clip=2,tiles=8", "sci:medium", "zerodce", "zerodcepp:scale=8",
// "onnx:PATH,preset=enlightengan", "sci:medium+denoise=bilateral".
// list_methods() (and `darkslam enhance --list`) documents every method, parameter and default;
// the grammar is in spec.h. An Enhancer is used by one thread at a time; it uses all cores.
#pragma once

#include <cstdint>
#include <filesystem>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include <opencv2/core/mat.hpp>

namespace darkslam::enhance {

// What a method measured of the frame's light and did about it (NaN: not measured).
struct FrameLight {
  double exposure_dn = std::numeric_limits<double>::quiet_NaN();  // mean brightness of the input
  double noise_dn = std::numeric_limits<double>::quiet_NaN();     // input noise sigma at that brightness
  double gain = std::numeric_limits<double>::quiet_NaN();         // brightness gain applied
  double gamma = std::numeric_limits<double>::quiet_NaN();        // tone-curve exponent applied
};

struct EnhanceOutput {
  cv::Mat gray;   // CV_8UC1: what feature extraction uses
  cv::Mat color;  // CV_8UC3 BGR where the method makes a colour result; empty otherwise
  FrameLight light;
};

class Enhancer {
 public:
  virtual ~Enhancer() = default;
  // Canonical spec with every parameter spelled out, e.g. "gamma:g=2".
  virtual std::string spec() const = 0;
  // `in` is 8-bit gray (CV_8UC1) or BGR (CV_8UC3). Internal buffers are reused between calls;
  // `out` may alias them, so its contents are valid until the next call.
  virtual void apply(const cv::Mat& in, EnhanceOutput& out) = 0;
  // The same for a frame taken at t_ns: methods that follow the light over time (auto) use the
  // clock instead of a nominal frame rate. Others ignore the time.
  virtual void apply_at(const cv::Mat& in, int64_t t_ns, EnhanceOutput& out) {
    (void)t_ns;
    apply(in, out);
  }
  // Forgets state carried between frames (temporal filters); a no-op for stateless methods.
  virtual void reset() {}
};

struct EnhancerOptions {
  // Folder of the learned models' weights (*.f32.bin + *.json); empty: $DARKSLAM_MODELS, then
  // ../shared/models relative to the working directory.
  std::filesystem::path models_dir;
};

// Throws darkslam::Error for an unknown method, a bad parameter or missing weights.
std::unique_ptr<Enhancer> make_enhancer(const std::string& spec, const EnhancerOptions& options = {});

struct MethodInfo {
  std::string name;        // "gamma"
  std::string parameters;  // "g=2 (gamma; out = 255 (in/255)^(1/g))"
  std::string summary;
};
// Every method with its parameters and defaults (for `darkslam enhance --list`).
std::vector<MethodInfo> list_methods();

}  // namespace darkslam::enhance
