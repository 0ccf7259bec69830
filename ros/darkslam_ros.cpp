// darkslam_ros: DarkSLAM as a ROS 1 node, over the library's public API (darkslam/darkslam.h:
// the pipeline of `darkslam run`, one frame per track() call).
//
// Subscribes  image        sensor_msgs/Image, mono8, bgr8 or rgb8 (remap it: image:=/camera/image_raw)
// Publishes   ~pose        geometry_msgs/PoseStamped, T_map_camera of each tracked frame (header stamp of the image)
//             ~path        nav_msgs/Path, the tracked poses of the current map
//             ~state       std_msgs/String, NOT_INITIALIZED, OK, LOST or ROTATION_ONLY, one per frame
//             ~map_points  sensor_msgs/PointCloud2 (x, y, z float32, map frame), every ~map_points_period s
//             /tf          map_frame -> camera_frame
// Parameters  ~settings (ORB-SLAM2 settings YAML, required), ~enhancer (auto), ~vocabulary, ~models,
//             ~seed (0), ~mapping_thread (true; false: inline mapping, deterministic for a seed),
//             ~loop_closing (true), ~queue_size (1: a frame that arrives while one is tracked replaces
//             the waiting one, as darkslam run --realtime drops), ~map_frame (map), ~camera_frame (camera),
//             ~map_points_period (1.0 s), ~max_frames (0; else shut down after that many frames),
//             ~out (a folder: at shutdown, darkslam run's outputs: trajectory.txt, states.txt, summary.json, ...)
// Exit status 0; 1 when the master is unreachable, a parameter is wrong, a frame cannot be tracked
// (unsupported encoding, timestamps going back): then the outputs hold the frames up to there.
#include <cv_bridge/cv_bridge.h>
#include <geometry_msgs/PoseStamped.h>
#include <image_transport/image_transport.h>
#include <nav_msgs/Path.h>
#include <ros/ros.h>
#include <sensor_msgs/PointCloud2.h>
#include <sensor_msgs/point_cloud2_iterator.h>
#include <std_msgs/String.h>
#include <tf2_ros/transform_broadcaster.h>

#include <Eigen/Geometry>
#include <cstdio>
#include <memory>
#include <string>

#include "darkslam/darkslam.h"

namespace {

struct NodeParams {
  std::string settings, out, map_frame = "map", camera_frame = "camera";
  darkslam::Options options;
  int queue_size = 1;
  int max_frames = 0;
  double map_points_period_s = 1.0;
};

NodeParams read_params(const ros::NodeHandle& p) {
  NodeParams n;
  p.getParam("settings", n.settings);
  p.param<std::string>("enhancer", n.options.enhancer, n.options.enhancer);
  p.param<std::string>("vocabulary", n.options.vocabulary, "");
  p.param<std::string>("models", n.options.models, "");
  int seed = 0;
  p.param("seed", seed, 0);
  n.options.seed = static_cast<uint64_t>(seed);
  p.param("mapping_thread", n.options.mapping_thread, true);
  p.param("loop_closing", n.options.loop_closing, true);
  n.options.pace_to_mapping = false;  // frames come at the camera's pace: none waits for mapping
  p.param("queue_size", n.queue_size, 1);
  p.param("max_frames", n.max_frames, 0);
  p.param("map_points_period", n.map_points_period_s, 1.0);
  p.param<std::string>("map_frame", n.map_frame, n.map_frame);
  p.param<std::string>("camera_frame", n.camera_frame, n.camera_frame);
  p.param<std::string>("out", n.out, "");
  if (n.settings.empty()) throw std::runtime_error("parameter ~settings (an ORB-SLAM2 settings YAML) is required");
  if (n.queue_size < 1) throw std::runtime_error("parameter ~queue_size must be >= 1, got " + std::to_string(n.queue_size));
  return n;
}

geometry_msgs::Pose to_pose(const Eigen::Matrix4d& T_map_c) {
  const Eigen::Quaterniond q(Eigen::Matrix3d(T_map_c.topLeftCorner<3, 3>()));
  geometry_msgs::Pose p;
  p.position.x = T_map_c(0, 3), p.position.y = T_map_c(1, 3), p.position.z = T_map_c(2, 3);
  p.orientation.x = q.x(), p.orientation.y = q.y(), p.orientation.z = q.z(), p.orientation.w = q.w();
  return p;
}

// An 8-bit gray or BGR view of the message; an exception naming the encoding otherwise.
cv::Mat to_gray_or_bgr(const sensor_msgs::ImageConstPtr& msg) {
  const std::string& enc = msg->encoding;
  if (enc == "mono8" || enc == "bgr8") return cv_bridge::toCvShare(msg)->image;
  if (enc == "rgb8") return cv_bridge::toCvCopy(msg, "bgr8")->image;
  throw std::runtime_error("unsupported image encoding '" + enc + "' (supported: mono8, bgr8, rgb8)");
}

class DarkSlamNode {
 public:
  DarkSlamNode(ros::NodeHandle& nh, ros::NodeHandle& private_nh, NodeParams params)
      : params_(std::move(params)), slam_(params_.settings, params_.options), transport_(nh) {
    pose_pub_ = private_nh.advertise<geometry_msgs::PoseStamped>("pose", 10);
    path_pub_ = private_nh.advertise<nav_msgs::Path>("path", 1);
    state_pub_ = private_nh.advertise<std_msgs::String>("state", 10);
    points_pub_ = private_nh.advertise<sensor_msgs::PointCloud2>("map_points", 1);
    image_sub_ = transport_.subscribe("image", static_cast<uint32_t>(params_.queue_size), &DarkSlamNode::on_image, this);
    points_timer_ = nh.createWallTimer(ros::WallDuration(params_.map_points_period_s),
                                       [this](const ros::WallTimerEvent&) { publish_map_points(); });
    ROS_INFO("darkslam_ros %s: settings %s, enhancer %s, mapping %s, seed %lu; subscribed to %s",
             darkslam::version().c_str(), params_.settings.c_str(), params_.options.enhancer.c_str(),
             params_.options.mapping_thread ? "threaded" : "inline", static_cast<unsigned long>(params_.options.seed),
             image_sub_.getTopic().c_str());
  }

  // Mapping finishes, the outputs are written; the exit status.
  int finish() {
    image_sub_.shutdown();
    slam_.finish();
    ROS_INFO("darkslam_ros: %zu frames, %zu tracked", frames_, tracked_);
    if (!params_.out.empty() && frames_ > 0) {
      slam_.write_outputs(params_.out);
      ROS_INFO("darkslam_ros: wrote %s/trajectory.txt, states.txt, summary.json", params_.out.c_str());
    }
    return failed_ ? 1 : 0;
  }

 private:
  void on_image(const sensor_msgs::ImageConstPtr& msg) {
    if (failed_) return;
    const int64_t t_ns = static_cast<int64_t>(msg->header.stamp.toNSec());
    try {
      publish(slam_.track(to_gray_or_bgr(msg), t_ns), msg->header.stamp);
    } catch (const std::exception& e) {
      ROS_FATAL("darkslam_ros: frame %zu on %s (stamp %.6f): %s", frames_, image_sub_.getTopic().c_str(),
                msg->header.stamp.toSec(), e.what());
      failed_ = true;
      ros::shutdown();
      return;
    }
    ++frames_;
    if (params_.max_frames > 0 && frames_ >= static_cast<size_t>(params_.max_frames)) ros::shutdown();
  }

  void publish(const darkslam::TrackResult& r, const ros::Time& stamp) {
    std_msgs::String state;
    state.data = darkslam::to_string(r.state);
    state_pub_.publish(state);
    if (!r.T_w_c) return;
    ++tracked_;
    geometry_msgs::PoseStamped pose;
    pose.header.stamp = stamp;
    pose.header.frame_id = params_.map_frame;
    pose.pose = to_pose(*r.T_w_c);
    pose_pub_.publish(pose);
    geometry_msgs::TransformStamped tf;
    tf.header = pose.header;
    tf.child_frame_id = params_.camera_frame;
    tf.transform.translation.x = pose.pose.position.x;
    tf.transform.translation.y = pose.pose.position.y;
    tf.transform.translation.z = pose.pose.position.z;
    tf.transform.rotation = pose.pose.orientation;
    tf_.sendTransform(tf);
    if (r.map_id != path_map_id_) path_.poses.clear();  // another map: another frame
    path_map_id_ = r.map_id;
    path_.header = pose.header;
    path_.poses.push_back(pose);
    if (path_pub_.getNumSubscribers() > 0) path_pub_.publish(path_);
  }

  void publish_map_points() {
    if (points_pub_.getNumSubscribers() == 0 || frames_ == 0) return;
    const std::vector<darkslam::MapPoint> points = slam_.map_points();
    sensor_msgs::PointCloud2 cloud;
    cloud.header.stamp = path_.header.stamp;
    cloud.header.frame_id = params_.map_frame;
    sensor_msgs::PointCloud2Modifier modifier(cloud);
    modifier.setPointCloud2FieldsByString(1, "xyz");
    modifier.resize(points.size());
    sensor_msgs::PointCloud2Iterator<float> x(cloud, "x"), y(cloud, "y"), z(cloud, "z");
    for (const darkslam::MapPoint& p : points) {
      *x = static_cast<float>(p.p_w.x()), *y = static_cast<float>(p.p_w.y()), *z = static_cast<float>(p.p_w.z());
      ++x, ++y, ++z;
    }
    points_pub_.publish(cloud);
  }

  NodeParams params_;
  darkslam::System slam_;
  image_transport::ImageTransport transport_;
  image_transport::Subscriber image_sub_;
  ros::Publisher pose_pub_, path_pub_, state_pub_, points_pub_;
  ros::WallTimer points_timer_;
  tf2_ros::TransformBroadcaster tf_;
  nav_msgs::Path path_;
  int path_map_id_ = -1;
  size_t frames_ = 0, tracked_ = 0;
  bool failed_ = false;
};

}  // namespace

int main(int argc, char** argv) {
  // ros::init sets the _name:=value parameters on the master and, by default, retries for ever
  // when there is none: give up after a moment instead, and say so.
  ros::master::setRetryTimeout(ros::WallDuration(1.0));
  ros::init(argc, argv, "darkslam");
  ros::master::setRetryTimeout(ros::WallDuration(0.0));  // 0: retry for ever again
  if (!ros::master::check()) {
    std::fprintf(stderr, "error: darkslam_ros: no ROS master at %s (start roscore, or set ROS_MASTER_URI)\n",
                 ros::master::getURI().c_str());
    return 1;
  }
  try {
    ros::NodeHandle nh, private_nh("~");
    DarkSlamNode node(nh, private_nh, read_params(private_nh));
    ros::spin();
    return node.finish();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: darkslam_ros: %s\n", e.what());
    return 1;
  }
}
