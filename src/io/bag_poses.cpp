// Pose topics of a ROS 1 bag as a trajectory (see io/bag.h): geometry_msgs/PoseStamped,
// geometry_msgs/TransformStamped and tf2_msgs/TFMessage (as /tf in the TUM RGB-D bags).
#include <fmt/format.h>
#include <geometry_msgs/PoseStamped.h>
#include <geometry_msgs/TransformStamped.h>
#include <rosbag/view.h>
#include <tf2_msgs/TFMessage.h>

#include <algorithm>
#include <set>

#include "common/error.h"
#include "io/bag_file.h"

namespace fs = std::filesystem;

namespace darkslam::io {
namespace {

const char* const kPose = "geometry_msgs/PoseStamped";
const char* const kTransform = "geometry_msgs/TransformStamped";
const char* const kTf = "tf2_msgs/TFMessage";

StampedPose from_transform(const geometry_msgs::TransformStamped& t) {
  const auto& q = t.transform.rotation;
  const auto& p = t.transform.translation;
  return {static_cast<int64_t>(t.header.stamp.toNSec()), SE3(Quat(q.w, q.x, q.y, q.z), Vec3(p.x, p.y, p.z))};
}

StampedPose from_pose(const geometry_msgs::PoseStamped& m) {
  const auto& q = m.pose.orientation;
  const auto& p = m.pose.position;
  return {static_cast<int64_t>(m.header.stamp.toNSec()), SE3(Quat(q.w, q.x, q.y, q.z), Vec3(p.x, p.y, p.z))};
}

// The transforms of a TFMessage topic whose child frame is `child` (Error listing the child
// frames when `child` is empty and there are several, or when none is `child`).
Trajectory tf_poses(const rosbag::Bag& bag, const fs::path& file, const std::string& topic, const std::string& child) {
  Trajectory out;
  std::set<std::string> children;
  for (const rosbag::MessageInstance& m : rosbag::View(bag, rosbag::TopicQuery(topic))) {
    const auto msg = m.instantiate<tf2_msgs::TFMessage>();
    if (!msg) fail("bag {} topic {}: a message cannot be read as {}", file.string(), topic, kTf);
    for (const auto& t : msg->transforms) {
      children.insert(t.child_frame_id);
      if (t.child_frame_id == child) out.push_back(from_transform(t));
    }
  }
  std::string names;
  for (const auto& c : children) names += (names.empty() ? "" : ", ") + c;
  if (child.empty() && children.size() == 1) return tf_poses(bag, file, topic, *children.begin());
  if (child.empty()) fail("bag {} topic {} has transforms to several frames ({}): choose one (--child-frame)", file.string(), topic, names);
  if (out.empty()) fail("bag {} topic {} has no transform to frame '{}' (its child frames: {})", file.string(), topic, child, names.empty() ? "none" : names);
  return out;
}

}  // namespace

Trajectory read_bag_poses(const fs::path& file, const std::string& topic, const std::string& child_frame) {
  auto bag = bag_detail::open_for_reading(file);
  const BagTopic t = bag_detail::pick_topic(file, bag_detail::topics(*bag), topic, {kPose, kTransform, kTf}, "pose");
  Trajectory out;
  if (t.type == kTf) {
    out = tf_poses(*bag, file, t.name, child_frame);
  } else {
    for (const rosbag::MessageInstance& m : rosbag::View(*bag, rosbag::TopicQuery(t.name))) {
      if (auto p = m.instantiate<geometry_msgs::PoseStamped>()) {
        out.push_back(from_pose(*p));
      } else if (auto tr = m.instantiate<geometry_msgs::TransformStamped>()) {
        out.push_back(from_transform(*tr));
      } else {
        fail("bag {} topic {}: a message cannot be read as {}", file.string(), t.name, t.type);
      }
    }
  }
  std::stable_sort(out.begin(), out.end(), [](const StampedPose& a, const StampedPose& b) { return a.t_ns < b.t_ns; });
  out.erase(std::unique(out.begin(), out.end(), [](const StampedPose& a, const StampedPose& b) { return a.t_ns == b.t_ns; }),
            out.end());
  if (out.empty()) fail("bag {} topic {} has no poses", file.string(), t.name);
  return out;
}

}  // namespace darkslam::io
