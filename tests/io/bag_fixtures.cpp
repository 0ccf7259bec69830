#include "bag_fixtures.h"

#include <geometry_msgs/PoseStamped.h>
#include <rosbag/bag.h>
#include <sensor_msgs/Image.h>
#include <tf2_msgs/TFMessage.h>

namespace darkslam::test {
namespace {
ros::Time stamp(int k) { return ros::Time(1, 0) + ros::Duration(0.1 * k); }
}  // namespace

void write_image_bag(const std::filesystem::path& file, const std::vector<std::string>& topics,
                     const std::string& encoding, int n) {
  rosbag::Bag bag(file.string(), rosbag::bagmode::Write);
  for (int k = 0; k < n; ++k) {
    for (const std::string& topic : topics) {
      sensor_msgs::Image im;
      im.header.stamp = stamp(k);
      im.width = 8, im.height = 6, im.encoding = encoding;
      im.step = 8 * 3 * 2;  // room for the widest encoding tested
      im.data.assign(static_cast<size_t>(im.step) * im.height, 0);
      bag.write(topic, im.header.stamp, im);
    }
  }
}

void write_pose_bag(const std::filesystem::path& file, int n) {
  rosbag::Bag bag(file.string(), rosbag::bagmode::Write);
  for (int k = 0; k < n; ++k) {
    geometry_msgs::PoseStamped p;
    p.header.stamp = stamp(k);
    p.header.frame_id = "world";
    p.pose.position.x = k;
    p.pose.orientation.w = 1;
    bag.write("/pose", p.header.stamp, p);
  }
}

void write_tf_bag(const std::filesystem::path& file, int n) {
  rosbag::Bag bag(file.string(), rosbag::bagmode::Write);
  for (int k = 0; k < n; ++k) {
    tf2_msgs::TFMessage m;
    geometry_msgs::TransformStamped t;
    t.header.stamp = stamp(k);
    t.header.frame_id = "world";
    t.child_frame_id = "kinect";
    t.transform.translation.x = k;
    t.transform.rotation.w = 1;
    m.transforms.push_back(t);
    t.header.frame_id = "kinect";
    t.child_frame_id = "camera";
    t.transform.translation.x = 0.5;
    m.transforms.push_back(t);
    bag.write("/tf", t.header.stamp, m);
  }
}

}  // namespace darkslam::test
