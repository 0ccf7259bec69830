// A dataset written as a ROS 1 bag (see io/bag.h): one image message per frame, stamped with the
// frame's timestamp (header and record time, so rosbag play replays it at the recorded rate),
// and the ground truth as geometry_msgs/PoseStamped.
#include <fmt/format.h>
#include <geometry_msgs/PoseStamped.h>
#include <sensor_msgs/CompressedImage.h>
#include <sensor_msgs/Image.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "common/error.h"
#include "io/atomic_file.h"
#include "io/bag_file.h"

namespace fs = std::filesystem;

namespace darkslam::io {
namespace {

ros::Time ros_time(int64_t t_ns) {
  ros::Time t;
  t.fromNSec(static_cast<uint64_t>(t_ns));
  return t;
}

bool is_compressed(const std::string& encoding) { return encoding == "png" || encoding == "jpeg"; }

// 8-bit gray or BGR -> the channels `encoding` names.
cv::Mat to_encoding(const cv::Mat& image, const std::string& encoding) {
  cv::Mat out;
  if (encoding == "mono8") {
    if (image.channels() == 1) return image;
    cv::cvtColor(image, out, cv::COLOR_BGR2GRAY);
  } else if (encoding == "rgb8") {
    cv::cvtColor(image, out, image.channels() == 1 ? cv::COLOR_GRAY2RGB : cv::COLOR_BGR2RGB);
  } else if (image.channels() == 1) {  // bgr8
    cv::cvtColor(image, out, cv::COLOR_GRAY2BGR);
  } else {
    return image;
  }
  return out;
}

sensor_msgs::Image raw_message(const Frame& f, const BagWriteOptions& o) {
  const cv::Mat image = to_encoding(f.image, o.encoding);
  sensor_msgs::Image msg;
  msg.header.stamp = ros_time(f.t_ns);
  msg.header.seq = static_cast<uint32_t>(f.index);
  msg.header.frame_id = o.frame_id;
  msg.height = static_cast<uint32_t>(image.rows);
  msg.width = static_cast<uint32_t>(image.cols);
  msg.encoding = o.encoding;
  msg.step = static_cast<uint32_t>(image.cols * image.channels());
  msg.data.resize(static_cast<size_t>(msg.step) * msg.height);
  for (int r = 0; r < image.rows; ++r) {
    std::copy(image.ptr<uint8_t>(r), image.ptr<uint8_t>(r) + msg.step, msg.data.begin() + r * msg.step);
  }
  return msg;
}

// As compressed_image_transport writes it ("bgr8; png compressed bgr8").
sensor_msgs::CompressedImage compressed_message(const Frame& f, const BagWriteOptions& o) {
  sensor_msgs::CompressedImage msg;
  msg.header.stamp = ros_time(f.t_ns);
  msg.header.seq = static_cast<uint32_t>(f.index);
  msg.header.frame_id = o.frame_id;
  const std::string pixels = f.image.channels() == 1 ? "mono8" : "bgr8";
  msg.format = fmt::format("{}; {} compressed {}", pixels, o.encoding, pixels);
  if (!cv::imencode(o.encoding == "png" ? ".png" : ".jpg", f.image, msg.data)) {
    fail("cannot encode frame {} as {}", f.index, o.encoding);
  }
  return msg;
}

void write_ground_truth(rosbag::Bag& bag, const Trajectory& gt, int64_t first_ns, int64_t last_ns,
                        const std::string& topic) {
  const int64_t margin_ns = 1'000'000'000;
  uint32_t seq = 0;
  for (const StampedPose& p : gt) {
    if (p.t_ns < first_ns - margin_ns || p.t_ns > last_ns + margin_ns) continue;
    geometry_msgs::PoseStamped msg;
    msg.header.stamp = ros_time(p.t_ns);
    msg.header.seq = seq++;
    msg.header.frame_id = "world";
    const Vec3& t = p.T_w_c.translation();
    const Quat& q = p.T_w_c.quat();
    msg.pose.position.x = t.x(), msg.pose.position.y = t.y(), msg.pose.position.z = t.z();
    msg.pose.orientation.x = q.x(), msg.pose.orientation.y = q.y(), msg.pose.orientation.z = q.z();
    msg.pose.orientation.w = q.w();
    bag.write(topic, msg.header.stamp, msg);
  }
}

// `o.encoding` "auto" is resolved by the first frame.
size_t write_frames(Dataset& source, rosbag::Bag& bag, BagWriteOptions& o, int64_t* first_ns, int64_t* last_ns) {
  size_t n = 0;
  while (o.max_frames == 0 || n < o.max_frames) {
    auto f = source.next();
    if (!f) break;
    if (o.encoding == "auto") o.encoding = f->image.channels() == 1 ? "mono8" : "rgb8";
    if (n == 0) *first_ns = f->t_ns;
    *last_ns = f->t_ns;
    if (is_compressed(o.encoding)) {
      bag.write(o.image_topic, ros_time(f->t_ns), compressed_message(*f, o));
    } else {
      bag.write(o.image_topic, ros_time(f->t_ns), raw_message(*f, o));
    }
    ++n;
  }
  return n;
}

}  // namespace

std::string bag_write_encodings() { return "auto, rgb8, bgr8, mono8, png, jpeg"; }

BagWriteResult write_bag(Dataset& source, const fs::path& out, const BagWriteOptions& options) {
  BagWriteOptions o = options;
  const std::string e = o.encoding;
  if (e != "auto" && e != "rgb8" && e != "bgr8" && e != "mono8" && !is_compressed(e)) {
    fail("unknown bag image encoding '{}' (expected {})", e, bag_write_encodings());
  }
  if (o.image_topic.empty() || o.image_topic[0] != '/') fail("image topic '{}' must start with '/'", o.image_topic);
  if (out.has_parent_path()) ensure_directory(out.parent_path());
  const fs::path temp = AtomicFile::temp_path_for(out);
  size_t n = 0;
  try {
    rosbag::Bag bag(temp.string(), rosbag::bagmode::Write);
    int64_t first_ns = 0, last_ns = 0;
    n = write_frames(source, bag, o, &first_ns, &last_ns);
    if (n == 0) fail("dataset {} has no frames to write", source.root().string());
    if (!o.ground_truth_topic.empty() && source.ground_truth()) {
      write_ground_truth(bag, *source.ground_truth(), first_ns, last_ns, o.ground_truth_topic);
    }
    bag.close();
    fs::rename(temp, out);
  } catch (const rosbag::BagException& ex) {
    std::error_code ec;
    fs::remove(temp, ec);
    fail("cannot write bag {}: {}", out.string(), ex.what());
  } catch (...) {
    std::error_code ec;
    fs::remove(temp, ec);
    throw;
  }
  return {n, o.encoding};
}

}  // namespace darkslam::io
