// Live sources through OpenCV's VideoCapture: a V4L2 camera (camera:N) or a GStreamer pipeline
// ending in appsink (gst:PIPELINE). A thread reads the source continuously and keeps only the
// newest frame, stamped at its arrival by the system clock: a caller slower than the camera
// always gets the latest image, and the frames it could not take are counted as dropped (as a
// robot's camera driver drops them), instead of queueing up and falling ever further behind.
#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <mutex>
#include <opencv2/videoio.hpp>
#include <thread>

#include "common/error.h"
#include "common/interrupt.h"
#include "io/dataset.h"

namespace darkslam::io {

namespace {

int64_t now_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch())
      .count();
}

class LiveDataset : public Dataset {
 public:
  LiveDataset(std::string name, cv::VideoCapture capture, const DatasetOptions& options)
      : Dataset(DatasetKind::Live, std::move(name)), capture_(std::move(capture)) {
    options_ = options;
    reader_ = std::thread([this] { read_loop(); });
  }

  ~LiveDataset() override {
    {
      std::lock_guard lock(mutex_);
      stop_ = true;
    }
    reader_.join();  // a read returns within a frame period
  }

  size_t size() const override { return 0; }

  size_t frames_dropped() const override {
    std::lock_guard lock(mutex_);
    return dropped_;
  }

  std::optional<Frame> next() override {
    std::unique_lock lock(mutex_);
    // Wake up now and then to see a stop request (Ctrl-C) while the source is silent.
    while (!(sequence_ > taken_ || ended_ || interrupted())) {
      arrived_.wait_for(lock, std::chrono::milliseconds(100));
    }
    if (interrupted() || sequence_ == taken_) {
      if (!error_.empty()) fail("{}", error_);
      return std::nullopt;
    }
    dropped_ += sequence_ - taken_ - 1;
    taken_ = sequence_;
    Frame f;
    f.index = static_cast<size_t>(sequence_ - 1);
    f.t_ns = latest_t_ns_;
    cv::Mat image = std::move(latest_);
    lock.unlock();
    f.image = conform(image, fmt::format("{} frame {}", root_.string(), f.index));
    return f;
  }

  void rewind() override { fail("{} is a live source: it cannot be rewound", root_.string()); }

 private:
  void read_loop() {
    cv::Mat image;
    int64_t last_t_ns = 0;
    for (;;) {
      {
        std::lock_guard lock(mutex_);
        if (stop_) break;
      }
      if (!capture_.read(image) || image.empty()) break;  // the source ended (or was unplugged)
      const int64_t t_ns = std::max(now_ns(), last_t_ns + 1);  // strictly increasing
      last_t_ns = t_ns;
      std::lock_guard lock(mutex_);
      latest_ = image.clone();
      latest_t_ns_ = t_ns;
      ++sequence_;
      arrived_.notify_one();
    }
    std::lock_guard lock(mutex_);
    ended_ = true;
    if (sequence_ == 0 && !stop_) error_ = fmt::format("{} delivered no frame", root_.string());
    arrived_.notify_one();
  }

  cv::VideoCapture capture_;
  std::thread reader_;
  mutable std::mutex mutex_;
  std::condition_variable arrived_;
  cv::Mat latest_;
  int64_t latest_t_ns_ = 0;
  uint64_t sequence_ = 0;  // frames read so far
  uint64_t taken_ = 0;     // sequence number of the last frame next() returned
  size_t dropped_ = 0;
  bool ended_ = false;
  bool stop_ = false;
  std::string error_;
};

}  // namespace

std::unique_ptr<Dataset> open_camera(const std::string& device, const DatasetOptions& options) {
  if (device.empty()) fail("camera: needs a device, e.g. camera:0 or camera:/dev/video0");
  cv::VideoCapture capture;
  const bool is_index = device.find_first_not_of("0123456789") == std::string::npos;
  const bool opened = is_index ? capture.open(std::stoi(device), cv::CAP_V4L2) : capture.open(device, cv::CAP_V4L2);
  if (!opened || !capture.isOpened()) {
    fail("cannot open camera {} (V4L2): no such device, or it is busy (ls /dev/video*)", device);
  }
  if (options.capture_size.width > 0) {
    capture.set(cv::CAP_PROP_FRAME_WIDTH, options.capture_size.width);
    capture.set(cv::CAP_PROP_FRAME_HEIGHT, options.capture_size.height);
  }
  if (options.fps > 0) capture.set(cv::CAP_PROP_FPS, options.fps);
  return std::make_unique<LiveDataset>("camera:" + device, std::move(capture), options);
}

std::unique_ptr<Dataset> open_gstreamer(const std::string& pipeline, const DatasetOptions& options) {
  if (pipeline.find("appsink") == std::string::npos) {
    fail("gst: pipeline must end in appsink (e.g. gst:\"videotestsrc ! videoconvert ! appsink\"): {}", pipeline);
  }
  cv::VideoCapture capture;
  if (!capture.open(pipeline, cv::CAP_GSTREAMER) || !capture.isOpened()) {
    fail("cannot open the GStreamer pipeline \"{}\": an unknown element, a missing plugin, or a pixel format "
         "OpenCV cannot read (GRAY8, GRAY16_LE, BGR, RGB, I420, NV12 and others are; end with videoconvert ! "
         "video/x-raw,format=GRAY8 ! appsink); try it with gst-launch-1.0, appsink replaced by fakesink",
         pipeline);
  }
  return std::make_unique<LiveDataset>("gst:" + pipeline, std::move(capture), options);
}

}  // namespace darkslam::io
