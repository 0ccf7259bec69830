// Classical enhancers on the gray image: identity, gamma curve, global histogram equalization
// and CLAHE (OpenCV), and the input checks every enhancer shares. A BGR input is converted to gray first; they make no colour result.
#include <opencv2/imgproc.hpp>

#include <cmath>

#include "common/error.h"
#include "enhance/methods.h"

namespace darkslam::enhance {

void check_input(const cv::Mat& in, const std::string& spec) {
  if (in.empty()) fail("enhancer {}: empty input image", spec);
  if (in.type() != CV_8UC1 && in.type() != CV_8UC3) {
    fail("enhancer {}: expected an 8-bit gray or BGR image (CV_8UC1 or CV_8UC3), got {}", spec,
         cv::typeToString(in.type()));
  }
}

const cv::Mat& gray_of(const cv::Mat& in, cv::Mat& buffer) {
  if (in.channels() == 1) return in;
  cv::cvtColor(in, buffer, cv::COLOR_BGR2GRAY);
  return buffer;
}

namespace {

class GrayEnhancer : public Enhancer {
 public:
  void apply(const cv::Mat& in, EnhanceOutput& out) override {
    check_input(in, spec());
    process(gray_of(in, gray_in_), result_);
    out.gray = result_;
    out.color = cv::Mat();
  }

 protected:
  virtual void process(const cv::Mat& gray, cv::Mat& dst) = 0;

 private:
  cv::Mat gray_in_, result_;
};

class NoneEnhancer : public GrayEnhancer {
 public:
  std::string spec() const override { return "none"; }

 protected:
  void process(const cv::Mat& gray, cv::Mat& dst) override { gray.copyTo(dst); }
};

class GammaEnhancer : public GrayEnhancer {
 public:
  explicit GammaEnhancer(double g) : g_(g), lut_(1, 256, CV_8U) {
    for (int i = 0; i < 256; ++i) {
      lut_.at<uint8_t>(i) = cv::saturate_cast<uint8_t>(255.0 * std::pow(i / 255.0, 1.0 / g));
    }
  }
  std::string spec() const override { return "gamma:g=" + format_number(g_); }

 protected:
  void process(const cv::Mat& gray, cv::Mat& dst) override { cv::LUT(gray, lut_, dst); }

 private:
  double g_;
  cv::Mat lut_;
};

class HistEnhancer : public GrayEnhancer {
 public:
  std::string spec() const override { return "hist"; }

 protected:
  void process(const cv::Mat& gray, cv::Mat& dst) override { cv::equalizeHist(gray, dst); }
};

class ClaheEnhancer : public GrayEnhancer {
 public:
  ClaheEnhancer(double clip, int tiles) : clip_(clip), tiles_(tiles), clahe_(cv::createCLAHE(clip, {tiles, tiles})) {}
  std::string spec() const override { return "clahe:clip=" + format_number(clip_) + ",tiles=" + std::to_string(tiles_); }

 protected:
  void process(const cv::Mat& gray, cv::Mat& dst) override { clahe_->apply(gray, dst); }

 private:
  double clip_;
  int tiles_;
  cv::Ptr<cv::CLAHE> clahe_;
};

}  // namespace

std::unique_ptr<Enhancer> make_none() { return std::make_unique<NoneEnhancer>(); }
std::unique_ptr<Enhancer> make_gamma(double g) { return std::make_unique<GammaEnhancer>(g); }
std::unique_ptr<Enhancer> make_hist() { return std::make_unique<HistEnhancer>(); }
std::unique_ptr<Enhancer> make_clahe(double clip, int tiles) { return std::make_unique<ClaheEnhancer>(clip, tiles); }

}  // namespace darkslam::enhance
