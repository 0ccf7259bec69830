// A ROS 1 bag's image topic as a dataset (see io/bag.h): sensor_msgs/Image in mono8, bgr8 or
// rgb8, or sensor_msgs/CompressedImage (anything OpenCV decodes: JPEG, PNG), in the bag's time
// order, stamped by the message header.
#include <fmt/format.h>
#include <rosbag/view.h>
#include <sensor_msgs/CompressedImage.h>
#include <sensor_msgs/Image.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "common/error.h"
#include "io/bag_file.h"
#include "io/text.h"

namespace fs = std::filesystem;

namespace darkslam::io {
namespace {

const char* const kImage = "sensor_msgs/Image";
const char* const kCompressed = "sensor_msgs/CompressedImage";

int64_t stamp_ns(const ros::Time& header_stamp, const ros::Time& record_time) {
  const ros::Time& t = header_stamp.isZero() ? record_time : header_stamp;
  return static_cast<int64_t>(t.toNSec());
}

class BagDataset : public Dataset {
 public:
  BagDataset(const fs::path& file, const std::string& topic, const DatasetOptions& options)
      : Dataset(DatasetKind::Bag, file) {
    options_ = options;
    bag_ = bag_detail::open_for_reading(file);
    const auto topics = bag_detail::topics(*bag_);
    topic_ = bag_detail::pick_topic(file, topics, topic, {kImage, kCompressed}, "image");
    view_ = std::make_unique<rosbag::View>(*bag_, rosbag::TopicQuery(topic_.name));
    cursor_ = view_->begin();
    read_ground_truth(file);
  }

  size_t size() const override { return topic_.messages; }

  std::optional<Frame> next() override {
    if (cursor_ == view_->end()) return std::nullopt;
    const rosbag::MessageInstance& m = *cursor_;
    Frame f;
    f.index = index_;
    cv::Mat image = topic_.type == kImage ? decode_raw(m, &f.t_ns) : decode_compressed(m, &f.t_ns);
    if (index_ > 0 && f.t_ns <= last_t_ns_) {
      fail("bag {} topic {}: message {} has timestamp {}, which does not increase (previous {})", root_.string(),
           topic_.name, index_, format_seconds(f.t_ns), format_seconds(last_t_ns_));
    }
    f.image = conform(std::move(image), what());
    last_t_ns_ = f.t_ns;
    ++index_;
    ++cursor_;
    return f;
  }

  void rewind() override {
    cursor_ = view_->begin();
    index_ = 0;
  }

 private:
  std::string what() const { return fmt::format("{} topic {} message {}", root_.string(), topic_.name, index_); }

  cv::Mat decode_raw(const rosbag::MessageInstance& m, int64_t* t_ns) const {
    const auto msg = m.instantiate<sensor_msgs::Image>();
    if (!msg) fail("{}: cannot be read as {}", what(), kImage);
    *t_ns = stamp_ns(msg->header.stamp, m.getTime());
    const std::string& enc = msg->encoding;
    const int channels = enc == "mono8" ? 1 : (enc == "bgr8" || enc == "rgb8") ? 3 : 0;
    if (channels == 0) {
      fail("{}: unsupported image encoding '{}' (supported: mono8, bgr8, rgb8; or sensor_msgs/CompressedImage)",
           what(), enc);
    }
    const size_t row_bytes = static_cast<size_t>(msg->width) * channels;
    if (msg->width == 0 || msg->height == 0 || msg->step < row_bytes ||
        msg->data.size() < static_cast<size_t>(msg->step) * msg->height) {
      fail("{}: {}x{} {} image with step {} and {} bytes of data is inconsistent", what(), msg->width, msg->height,
           enc, msg->step, msg->data.size());
    }
    const cv::Mat view(static_cast<int>(msg->height), static_cast<int>(msg->width), CV_8UC(channels),
                       const_cast<uint8_t*>(msg->data.data()), msg->step);
    cv::Mat image;
    if (enc == "rgb8") {
      cv::cvtColor(view, image, cv::COLOR_RGB2BGR);
    } else {
      image = view.clone();
    }
    return image;
  }

  // Decoded as the file-based readers decode their image files, so a PNG-compressed bag gives
  // the frames of the PNG folder it was written from.
  cv::Mat decode_compressed(const rosbag::MessageInstance& m, int64_t* t_ns) const {
    const auto msg = m.instantiate<sensor_msgs::CompressedImage>();
    if (!msg) fail("{}: cannot be read as {}", what(), kCompressed);
    *t_ns = stamp_ns(msg->header.stamp, m.getTime());
    const int flags = options_.color == ColorMode::Gray    ? cv::IMREAD_GRAYSCALE
                      : options_.color == ColorMode::Color ? cv::IMREAD_COLOR
                                                           : (cv::IMREAD_ANYCOLOR | cv::IMREAD_ANYDEPTH);
    cv::Mat image;
    try {
      image = cv::imdecode(msg->data, flags);
    } catch (const cv::Exception& e) {
      fail("{}: cannot decode the '{}' image: {}", what(), msg->format, e.what());
    }
    if (image.empty()) fail("{}: cannot decode the '{}' image ({} bytes)", what(), msg->format, msg->data.size());
    return image;
  }

  void read_ground_truth(const fs::path& file) {
    for (const BagTopic& t : bag_detail::topics(*bag_)) {
      if (t.type != "geometry_msgs/PoseStamped" && t.type != "geometry_msgs/TransformStamped") continue;
      if (ground_truth_) {  // two candidates: none is taken (darkslam bag-gt exports either)
        ground_truth_.reset();
        return;
      }
      ground_truth_ = read_bag_poses(file, t.name);
    }
  }

  std::unique_ptr<rosbag::Bag> bag_;  // before view_, which refers to it
  BagTopic topic_;
  std::unique_ptr<rosbag::View> view_;
  rosbag::View::iterator cursor_;
  size_t index_ = 0;
  int64_t last_t_ns_ = 0;
};

}  // namespace

std::unique_ptr<Dataset> open_bag(const fs::path& file, const std::string& topic, const DatasetOptions& options) {
  return std::make_unique<BagDataset>(file, topic, options);
}

}  // namespace darkslam::io
