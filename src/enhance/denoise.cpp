// Denoising that combines with any enhancer ("METHOD+denoise=KIND,..."). Amplified shot noise
// and quantization steps make corners that do not repeat from frame to frame; these filters
// trade a little detail for repeatability: OpenCV's bilateral, guided (ximgproc) and non-local
// means filters, and a recursive temporal average over consecutive frames.
#include <opencv2/imgproc.hpp>
#include <opencv2/photo.hpp>
#include <opencv2/ximgproc/edge_filter.hpp>

#include <cmath>

#include "common/error.h"
#include "enhance/methods.h"

namespace darkslam::enhance {

namespace {

std::string at_text(bool pre) { return pre ? "pre" : "post"; }

class BilateralDenoiser : public Denoiser {
 public:
  BilateralDenoiser(ParamReader& p, bool pre) {
    pre_ = pre;
    d_ = p.integer("d", 5, 1, 15);
    sigma_color_ = p.number("sigma_color", 20, 0.1, 255);
    sigma_space_ = p.number("sigma_space", 3, 0.1, 50);
  }
  std::string spec() const override {
    return "denoise=bilateral,d=" + std::to_string(d_) + ",sigma_color=" + format_number(sigma_color_) +
           ",sigma_space=" + format_number(sigma_space_) + ",at=" + at_text(pre_);
  }
  void apply(const cv::Mat& in, cv::Mat& out) override { cv::bilateralFilter(in, out, d_, sigma_color_, sigma_space_); }

 private:
  int d_;
  double sigma_color_, sigma_space_;
};

class GuidedDenoiser : public Denoiser {
 public:
  GuidedDenoiser(ParamReader& p, bool pre) {
    pre_ = pre;
    radius_ = p.integer("radius", 4, 1, 32);
    eps_ = p.number("eps", 100, 1e-3, 65025);
  }
  std::string spec() const override {
    return "denoise=guided,radius=" + std::to_string(radius_) + ",eps=" + format_number(eps_) + ",at=" + at_text(pre_);
  }
  // The image guides itself: an edge-preserving smoother (He et al., TPAMI 2013); eps is in
  // squared 8-bit levels (100 = a standard deviation of 10 levels is smoothed away).
  void apply(const cv::Mat& in, cv::Mat& out) override { cv::ximgproc::guidedFilter(in, in, out, radius_, eps_); }

 private:
  int radius_;
  double eps_;
};

class NlmDenoiser : public Denoiser {
 public:
  NlmDenoiser(ParamReader& p, bool pre) {
    pre_ = pre;
    h_ = p.number("h", 7, 0.1, 100);
    template_ = p.integer("template", 7, 3, 21);
    search_ = p.integer("search", 21, 3, 63);
    if (template_ % 2 == 0 || search_ % 2 == 0) fail("denoise=nlm: template and search must be odd, got {} and {}", template_, search_);
  }
  std::string spec() const override {
    return "denoise=nlm,h=" + format_number(h_) + ",template=" + std::to_string(template_) +
           ",search=" + std::to_string(search_) + ",at=" + at_text(pre_);
  }
  void apply(const cv::Mat& in, cv::Mat& out) override {
    const auto h = static_cast<float>(h_);
    if (in.channels() == 3) {
      cv::fastNlMeansDenoisingColored(in, out, h, h, template_, search_);
    } else {
      cv::fastNlMeansDenoising(in, out, h, template_, search_);
    }
  }

 private:
  double h_;
  int template_, search_;
};

// state += alpha (in - state) per pixel, restarting from the new value where it differs from
// the state by more than `threshold` levels (motion, so that moving edges do not smear).
class TemporalDenoiser : public Denoiser {
 public:
  TemporalDenoiser(ParamReader& p, bool pre) {
    pre_ = pre;
    alpha_ = p.number("alpha", 0.5, 0.01, 1);
    threshold_ = p.number("threshold", 20, 0, 255);
  }
  std::string spec() const override {
    return "denoise=temporal,alpha=" + format_number(alpha_) + ",threshold=" + format_number(threshold_) +
           ",at=" + at_text(pre_);
  }
  void reset() override { state_.release(); }
  void apply(const cv::Mat& in, cv::Mat& out) override {
    const int cols = in.cols * in.channels();
    if (state_.empty() || state_.rows != in.rows || state_.cols != cols) {
      in.reshape(1).convertTo(state_, CV_32F);
      in.copyTo(out);
      return;
    }
    out.create(in.size(), in.type());
    const auto alpha = static_cast<float>(alpha_), threshold = static_cast<float>(threshold_);
    for (int y = 0; y < in.rows; ++y) {
      const uint8_t* src = in.ptr<uint8_t>(y);
      float* s = state_.ptr<float>(y);
      uint8_t* d = out.ptr<uint8_t>(y);
      for (int i = 0; i < cols; ++i) {
        const float v = src[i];
        const float diff = v - s[i];
        const float next = std::fabs(diff) > threshold ? v : s[i] + alpha * diff;
        s[i] = next;
        d[i] = static_cast<uint8_t>(next + 0.5f);
      }
    }
  }

 private:
  double alpha_, threshold_;
  cv::Mat state_;  // CV_32F, channels interleaved
};

class DenoisedEnhancer : public Enhancer {
 public:
  DenoisedEnhancer(std::unique_ptr<Enhancer> inner, std::vector<std::unique_ptr<Denoiser>> denoisers)
      : inner_(std::move(inner)), denoisers_(std::move(denoisers)), buffers_(denoisers_.size()) {}

  std::string spec() const override {
    std::string s = inner_->spec();
    for (const auto& d : denoisers_) {
      s += '+';
      s += d->spec();
    }
    return s;
  }

  void apply(const cv::Mat& in, EnhanceOutput& out) override { process(in, nullptr, out); }
  void apply_at(const cv::Mat& in, int64_t t_ns, EnhanceOutput& out) override { process(in, &t_ns, out); }

  void reset() override {
    inner_->reset();
    for (auto& d : denoisers_) d->reset();
  }

 private:
  // t_ns: the frame's time when it has one.
  void process(const cv::Mat& in, const int64_t* t_ns, EnhanceOutput& out) {
    check_input(in, spec());
    const cv::Mat* x = &in;
    for (size_t i = 0; i < denoisers_.size(); ++i) {
      if (!denoisers_[i]->pre()) continue;
      denoisers_[i]->apply(*x, buffers_[i]);
      x = &buffers_[i];
    }
    if (t_ns) {
      inner_->apply_at(*x, *t_ns, out);
    } else {
      inner_->apply(*x, out);
    }
    bool post = false;
    cv::Mat g = out.gray;
    for (size_t i = 0; i < denoisers_.size(); ++i) {
      if (denoisers_[i]->pre()) continue;
      denoisers_[i]->apply(g, buffers_[i]);
      g = buffers_[i];
      post = true;
    }
    if (post) {
      out.gray = g;
      out.color = cv::Mat();  // the colour result is not denoised: do not pair it with this gray
    }
  }

  std::unique_ptr<Enhancer> inner_;
  std::vector<std::unique_ptr<Denoiser>> denoisers_;
  std::vector<cv::Mat> buffers_;
};

}  // namespace

std::unique_ptr<Denoiser> make_denoiser(ParamReader& p, const std::string& kind) {
  const bool pre = p.choice("at", "post", {"post", "pre"}) == "pre";
  std::unique_ptr<Denoiser> d;
  if (kind == "bilateral") {
    d = std::make_unique<BilateralDenoiser>(p, pre);
  } else if (kind == "guided") {
    d = std::make_unique<GuidedDenoiser>(p, pre);
  } else if (kind == "nlm") {
    d = std::make_unique<NlmDenoiser>(p, pre);
  } else if (kind == "temporal") {
    d = std::make_unique<TemporalDenoiser>(p, pre);
  } else {
    fail("unknown denoiser '{}' (expected bilateral, guided, nlm or temporal)", kind);
  }
  p.finish();
  return d;
}

std::unique_ptr<Enhancer> make_denoised(std::unique_ptr<Enhancer> inner, std::vector<std::unique_ptr<Denoiser>> denoisers) {
  return std::make_unique<DenoisedEnhancer>(std::move(inner), std::move(denoisers));
}

std::vector<MethodInfo> denoiser_infos() {
  const std::string at = "; at=post (post: on the gray result, which then has no colour; pre: on the input)";
  return {
      {"+denoise=bilateral", "d=5 (pixel neighbourhood), sigma_color=20 (levels), sigma_space=3 (pixels)" + at,
       "edge-preserving bilateral filter (cv::bilateralFilter)"},
      {"+denoise=guided", "radius=4 (pixels), eps=100 (squared levels)" + at,
       "self-guided filter (cv::ximgproc::guidedFilter)"},
      {"+denoise=nlm", "h=7 (strength), template=7, search=21 (odd window sizes)" + at,
       "non-local means (cv::fastNlMeansDenoising); slow"},
      {"+denoise=temporal", "alpha=0.5 (weight of the new frame), threshold=20 (levels; larger changes restart)" + at,
       "recursive average over consecutive frames; reset() forgets the history"},
  };
}

}  // namespace darkslam::enhance
