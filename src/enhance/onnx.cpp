// Any image-to-image ONNX model through OpenCV DNN, with its I/O conventions declared in the
// spec: value ranges of input and output, channel order, and the padding the model needs
// (zeros at the bottom and right, cropped off afterwards). The preset `enlightengan` matches
// the widely used EnlightenGAN export: RGB in [0, 1], padded to (h / 16 + 1) * 16, output in
// [-1, 1], truncated to 8 bits.
#include <opencv2/dnn.hpp>
#include <opencv2/imgproc.hpp>

#include <filesystem>

#include "common/error.h"
#include "enhance/methods.h"

namespace darkslam::enhance {

int padded_size(int size, const std::string& rule, int multiple) {
  if (rule == "none") return size;
  if (multiple < 1) fail("padding multiple must be >= 1, got {}", multiple);
  if (rule == "up") return (size + multiple - 1) / multiple * multiple;
  if (rule == "plus") return (size / multiple + 1) * multiple;
  fail("unknown padding rule '{}' (expected none, up or plus)", rule);
}

void parse_range(const std::string& text, const std::string& what, float& lo, float& hi) {
  const size_t dots = text.find("..");
  bool ok = dots != std::string::npos && dots > 0;
  if (ok) {
    try {
      size_t used = 0;
      const std::string a = text.substr(0, dots), b = text.substr(dots + 2);
      lo = std::stof(a, &used);
      ok = used == a.size();
      hi = std::stof(b, &used);
      ok = ok && used == b.size() && hi > lo;
    } catch (const std::exception&) {
      ok = false;
    }
  }
  if (!ok) fail("{}: expected a value range LO..HI with LO < HI (e.g. 0..1 or -1..1), got '{}'", what, text);
}

namespace {

class OnnxEnhancer : public Enhancer {
 public:
  explicit OnnxEnhancer(const OnnxOptions& o) : o_(o) {
    std::error_code ec;
    if (!std::filesystem::is_regular_file(o.path, ec)) fail("onnx model {} not found", o.path);
    try {
      net_ = cv::dnn::readNetFromONNX(o.path);
    } catch (const cv::Exception& e) {
      fail("onnx model {}: OpenCV DNN cannot load it ({})", o.path, e.what());
    }
    if (net_.empty()) fail("onnx model {}: OpenCV DNN loaded an empty network", o.path);
  }

  std::string spec() const override {
    const auto range = [](float lo, float hi) { return format_number(lo) + ".." + format_number(hi); };
    return "onnx:path=" + o_.path + ",preset=" + o_.preset + ",in=" + range(o_.in_lo, o_.in_hi) +
           ",out=" + range(o_.out_lo, o_.out_hi) + ",order=" + (o_.rgb ? "rgb" : "bgr") + ",pad=" + o_.pad +
           ",pad_to=" + std::to_string(o_.pad_to) + ",round=" + (o_.rounding == Rounding::Nearest ? "nearest" : "trunc");
  }

  void apply(const cv::Mat& in, EnhanceOutput& out) override {
    check_input(in, spec());
    const int h = in.rows, w = in.cols;
    const int hp = padded_size(h, o_.pad, o_.pad_to), wp = padded_size(w, o_.pad, o_.pad_to);
    const int size[4] = {1, 3, hp, wp};
    blob_.create(4, size, CV_32F);
    blob_.setTo(0.0f);
    const float* unit = detail::unit_lut();
    const float span = o_.in_hi - o_.in_lo;
    for (int c = 0; c < 3; ++c) {
      // Tensor channel c holds R, G, B (rgb) or B, G, R (bgr); the image is BGR.
      const int byte = in.channels() == 1 ? 0 : (o_.rgb ? 2 - c : c);
      for (int y = 0; y < h; ++y) {
        const uint8_t* src = in.ptr<uint8_t>(y);
        float* dst = blob_.ptr<float>(0, c, y);
        for (int x = 0; x < w; ++x) dst[x] = unit[src[x * in.channels() + byte]] * span + o_.in_lo;
      }
    }
    net_.setInput(blob_);
    cv::Mat result = net_.forward();
    if (result.dims != 4 || result.size[0] != 1 || (result.size[1] != 3 && result.size[1] != 1) ||
        result.size[2] < h || result.size[3] < w) {
      fail("onnx model {}: output of shape {} for an input of 1x3x{}x{} (expected 1x3 or 1x1 x at least {}x{})", o_.path,
           shape_text(result), hp, wp, h, w);
    }
    const int channels = result.size[1];
    const float offset = o_.rounding == Rounding::Nearest ? 0.5f : 0.0f;
    const auto to_u8 = [&](float v) {
      float s = (v - o_.out_lo) / (o_.out_hi - o_.out_lo) * 255.0f;
      s += offset;
      s = s < 0.0f ? 0.0f : (s > 255.0f ? 255.0f : s);
      return static_cast<uint8_t>(s);
    };
    if (channels == 1) {
      gray_.create(h, w, CV_8UC1);
      for (int y = 0; y < h; ++y) {
        const float* src = result.ptr<float>(0, 0, y);
        uint8_t* dst = gray_.ptr<uint8_t>(y);
        for (int x = 0; x < w; ++x) dst[x] = to_u8(src[x]);
      }
      out.gray = gray_;
      out.color = cv::Mat();
      return;
    }
    color_.create(h, w, CV_8UC3);
    for (int c = 0; c < 3; ++c) {
      const int byte = o_.rgb ? 2 - c : c;
      for (int y = 0; y < h; ++y) {
        const float* src = result.ptr<float>(0, c, y);
        uint8_t* dst = color_.ptr<uint8_t>(y);
        for (int x = 0; x < w; ++x) dst[3 * x + byte] = to_u8(src[x]);
      }
    }
    cv::cvtColor(color_, gray_, cv::COLOR_BGR2GRAY);
    out.color = color_;
    out.gray = gray_;
  }

 private:
  static std::string shape_text(const cv::Mat& m) {
    std::string s;
    for (int i = 0; i < m.dims; ++i) {
      if (i) s += 'x';
      s += std::to_string(m.size[i]);
    }
    return s;
  }

  OnnxOptions o_;
  cv::dnn::Net net_;
  cv::Mat blob_, color_, gray_;
};

}  // namespace

std::unique_ptr<Enhancer> make_onnx(const OnnxOptions& options) { return std::make_unique<OnnxEnhancer>(options); }

}  // namespace darkslam::enhance
