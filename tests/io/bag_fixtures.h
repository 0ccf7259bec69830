// Small bags written for the tests with rosbag_storage (bag_fixtures.cpp is C++17, see
// io/bag.h); this header names no ROS type.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace darkslam::test {

// `n` 8x6 sensor_msgs/Image messages on each topic of `topics`, with `encoding` (its pixels are
// left zero: the readers must refuse or convert it by its name), stamped 1 s + k * 0.1 s.
void write_image_bag(const std::filesystem::path& file, const std::vector<std::string>& topics,
                     const std::string& encoding, int n);
// Only a geometry_msgs/PoseStamped topic /pose (n poses).
void write_pose_bag(const std::filesystem::path& file, int n);
// A tf2_msgs/TFMessage topic /tf with, per message, world->kinect (x = k) and kinect->camera
// (x = 0.5), n messages.
void write_tf_bag(const std::filesystem::path& file, int n);

}  // namespace darkslam::test
