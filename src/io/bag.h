// ROS 1 bags read and written with rosbag_storage (Debian's librosbag-storage-dev; no ROS master,
// no roscore): image topics as a dataset (open_bag, "bag:FILE[:TOPIC]" in open_dataset), pose
// topics as trajectories (darkslam bag-gt), and bags written from any dataset (darkslam make-bag).
//
// This header names no ROS type, so C++20 code includes it; the implementation (bag_*.cpp) is
// compiled as C++17, because ROS 1's generated message headers use std::allocator<void>::rebind,
// which C++20 removed. Built when rosbag_storage is found (DARKSLAM_HAVE_BAG).
#pragma once

#include <cstddef>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "io/dataset.h"
#include "io/trajectory.h"

namespace darkslam::io {

struct BagTopic {
  std::string name;
  std::string type;  // e.g. sensor_msgs/Image
  size_t messages = 0;
};

// The bag's topics in name order. Error naming the file when it is missing or not a ROS 1 bag.
std::vector<BagTopic> list_bag_topics(const std::filesystem::path& bag);

// Frames of `topic` (sensor_msgs/Image in mono8, bgr8 or rgb8, or sensor_msgs/CompressedImage),
// stamped by their header (the record time when the header's stamp is zero). An empty topic
// picks the bag's only image topic; Error listing the candidates when there are several or none.
// Ground truth: the bag's only geometry_msgs/PoseStamped or TransformStamped topic, if any.
std::unique_ptr<Dataset> open_bag(const std::filesystem::path& file, const std::string& topic,
                                  const DatasetOptions& options);

// Poses of a geometry_msgs/PoseStamped, geometry_msgs/TransformStamped or tf2_msgs/TFMessage
// topic (T_parent_child, i.e. the child's pose in the header's frame), sorted by header stamp, a
// repeated stamp kept once. An empty topic picks the bag's only pose topic. A TFMessage topic
// carries many transforms: `child_frame` selects them (Error listing the child frames when it is
// empty and there are several).
Trajectory read_bag_poses(const std::filesystem::path& bag, const std::string& topic,
                          const std::string& child_frame = "");

struct BagWriteOptions {
  std::string image_topic = "/camera/image_raw";
  // auto (mono8 for gray frames, rgb8 for colour ones), rgb8, bgr8, mono8 (sensor_msgs/Image)
  // or png, jpeg (sensor_msgs/CompressedImage)
  std::string encoding = "auto";
  std::string frame_id = "camera";
  // The source's ground truth as geometry_msgs/PoseStamped (frame "world"), within a second of
  // the frames written; empty: none.
  std::string ground_truth_topic = "/groundtruth";
  size_t max_frames = 0;  // 0: all
};
// "auto, rgb8, bgr8, mono8, png, jpeg".
std::string bag_write_encodings();

struct BagWriteResult {
  size_t frames = 0;
  std::string encoding;  // the one used (auto resolved)
};
// Writes the frames of `source` (from where it stands) into a new bag at `out`, written under a
// temporary name and renamed when complete.
BagWriteResult write_bag(Dataset& source, const std::filesystem::path& out, const BagWriteOptions& options);

}  // namespace darkslam::io
