// Helpers shared by the bag readers and the writer (bag_*.cpp, C++17: see io/bag.h). Includes
// rosbag_storage: only for those files.
#pragma once

#include <rosbag/bag.h>

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "io/bag.h"

namespace darkslam::io::bag_detail {

// Opens `file` for reading; Error naming it when missing, unreadable or not a ROS 1 bag.
std::unique_ptr<rosbag::Bag> open_for_reading(const std::filesystem::path& file);

std::vector<BagTopic> topics(const rosbag::Bag& bag);

// "/a (sensor_msgs/Image, 10 messages), /b (...)", or "none".
std::string describe(const std::vector<BagTopic>& topics);

// The topic named `wanted` (Error listing the bag's topics when it has none of that name, or
// when its type is not one of `types`), or, when `wanted` is empty, the only topic of one of
// `types` (Error listing the candidates when there are several or none). `what` names the kind
// of topic in the messages ("image", "pose").
BagTopic pick_topic(const std::filesystem::path& file, const std::vector<BagTopic>& topics, const std::string& wanted,
                    const std::vector<std::string>& types, const std::string& what);

}  // namespace darkslam::io::bag_detail
