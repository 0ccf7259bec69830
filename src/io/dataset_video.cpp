// A video file through OpenCV VideoCapture. Timestamps come from the container
// (CAP_PROP_POS_MSEC) unless --fps is given, then index / fps.
#include <fmt/format.h>

#include <cmath>
#include <opencv2/videoio.hpp>

#include "common/error.h"
#include "io/dataset.h"
#include "io/text.h"

namespace fs = std::filesystem;

namespace darkslam::io {

namespace {

class VideoDataset : public Dataset {
 public:
  VideoDataset(const fs::path& file, const DatasetOptions& options) : Dataset(DatasetKind::Video, file) {
    options_ = options;
    open();
    const double count = capture_.get(cv::CAP_PROP_FRAME_COUNT);
    size_ = count > 0 && std::isfinite(count) ? static_cast<size_t>(count) : 0;
    container_fps_ = capture_.get(cv::CAP_PROP_FPS);
    if (!(options_.fps > 0) && !(container_fps_ > 0 && std::isfinite(container_fps_))) {
      fail("video {} has no frame rate in its container: give it with --fps", file.string());
    }
  }

  size_t size() const override { return size_; }

  std::optional<Frame> next() override {
    cv::Mat image;
    if (!capture_.read(image) || image.empty()) return std::nullopt;
    Frame f;
    f.index = index_++;
    if (options_.fps > 0) {
      f.t_ns = static_cast<int64_t>(std::llround(static_cast<double>(f.index) * 1e9 / options_.fps));
    } else {
      const double ms = capture_.get(cv::CAP_PROP_POS_MSEC);
      // Some backends report the position after the frame, or nothing; fall back to index / fps.
      f.t_ns = std::isfinite(ms) && ms >= 0 ? static_cast<int64_t>(std::llround(ms * 1e6))
                                            : static_cast<int64_t>(std::llround(f.index * 1e9 / container_fps_));
      if (have_last_ && f.t_ns <= last_t_ns_) {
        f.t_ns = last_t_ns_ + static_cast<int64_t>(std::llround(1e9 / container_fps_));
      }
    }
    if (have_last_ && f.t_ns <= last_t_ns_) {
      fail("video {}: frame {} timestamp {} does not increase", root_.string(), f.index, format_seconds(f.t_ns));
    }
    last_t_ns_ = f.t_ns;
    have_last_ = true;
    f.image = conform(image, fmt::format("{} frame {}", root_.string(), f.index));
    return f;
  }

  void rewind() override {
    capture_.release();
    open();
    index_ = 0;
    have_last_ = false;
  }

 private:
  void open() {
    if (!capture_.open(root_.string()) || !capture_.isOpened()) {
      fail("cannot open video {} (unsupported codec or not a video file)", root_.string());
    }
  }

  cv::VideoCapture capture_;
  size_t size_ = 0;
  size_t index_ = 0;
  double container_fps_ = 0;
  int64_t last_t_ns_ = 0;
  bool have_last_ = false;
};

}  // namespace

std::unique_ptr<Dataset> open_video(const fs::path& file, const DatasetOptions& options) {
  require_exists(file, "video");
  return std::make_unique<VideoDataset>(file, options);
}

}  // namespace darkslam::io
