// ROS 1 bags (built with rosbag_storage, see src/io/bag.h):
//   darkslam bag-gt BAG [--topic T] [--child-frame F] --out FILE   a pose topic as a TUM trajectory
//   darkslam make-bag --dataset SPEC --out FILE.bag                 any dataset as a bag (to play to a node)
// Reading a bag as a dataset is `--dataset bag:FILE[:TOPIC]` of every command.
#include <fmt/format.h>

#include "command.h"
#include "common/error.h"
#include "io/bag.h"
#include "io/trajectory.h"

namespace darkslam::app {
namespace {

struct BagGtArgs {
  std::string bag, topic, child_frame, out;
};

int bag_gt(const BagGtArgs& a) {
  const io::Trajectory poses = io::read_bag_poses(a.bag, a.topic, a.child_frame);
  io::write_trajectory(a.out, poses, io::TrajectoryFormat::Tum);
  fmt::print("wrote {} ({} poses, {:.3f} s to {:.3f} s)\n", a.out, poses.size(), poses.front().t_s(),
             poses.back().t_s());
  return 0;
}

RunFn setup_bag_gt(CLI::App& sub) {
  auto a = std::make_shared<BagGtArgs>();
  sub.add_option("bag", a->bag, "ROS 1 bag")->required();
  sub.add_option("--topic", a->topic,
                 "geometry_msgs/PoseStamped, geometry_msgs/TransformStamped or tf2_msgs/TFMessage topic (default: "
                 "the bag's only one)");
  sub.add_option("--child-frame", a->child_frame,
                 "For a TFMessage topic (/tf): the frame whose pose to export (default: the only child frame)");
  sub.add_option("--out", a->out, "TUM trajectory to write (timestamp tx ty tz qx qy qz qw)")->required();
  return [a] { return bag_gt(*a); };
}

struct MakeBagArgs {
  std::string dataset, out;
  io::BagWriteOptions write;
  size_t start_frame = 0;
};

int make_bag(const MakeBagArgs& a) {
  io::DatasetOptions o;
  o.color = io::ColorMode::AsIs;  // as darkslam run reads it
  auto dataset = io::open_dataset(a.dataset, o);
  for (size_t i = 0; i < a.start_frame; ++i) {
    if (!dataset->next()) fail("dataset {} has only {} frames (--start-frame {})", a.dataset, i, a.start_frame);
  }
  const io::BagWriteResult r = io::write_bag(*dataset, a.out, a.write);
  fmt::print("wrote {} ({} frames on {} as {}{})\n", a.out, r.frames, a.write.image_topic, r.encoding,
             dataset->ground_truth() && !a.write.ground_truth_topic.empty()
                 ? fmt::format(", ground truth on {}", a.write.ground_truth_topic)
                 : std::string());
  return 0;
}

RunFn setup_make_bag(CLI::App& sub) {
  auto a = std::make_shared<MakeBagArgs>();
  sub.add_option("--dataset", a->dataset, "Input sequence (any dataset spec, e.g. a TUM folder)")->required();
  sub.add_option("--out", a->out, "Bag to write (written under a temporary name, renamed when complete)")->required();
  sub.add_option("--topic", a->write.image_topic, "Image topic")->capture_default_str();
  sub.add_option("--encoding", a->write.encoding,
                 "auto (mono8 for gray frames, else rgb8), rgb8, bgr8, mono8 (sensor_msgs/Image) or png, jpeg "
                 "(sensor_msgs/CompressedImage, lossless and lossy)")
      ->capture_default_str();
  sub.add_option("--frame-id", a->write.frame_id, "header.frame_id of the images")->capture_default_str();
  sub.add_option("--gt-topic", a->write.ground_truth_topic,
                 "Topic for the dataset's ground truth (geometry_msgs/PoseStamped); empty: none")
      ->capture_default_str();
  sub.add_option("--start-frame", a->start_frame, "First frame of the dataset to write (0-based)")->capture_default_str();
  sub.add_option("--max-frames", a->write.max_frames, "Frames to write (0: all)")->capture_default_str();
  return [a] { return make_bag(*a); };
}

Registration bag_gt_reg{"bag-gt", "Export a pose topic of a ROS 1 bag as a TUM trajectory", setup_bag_gt};
Registration make_bag_reg{"make-bag", "Write a dataset as a ROS 1 bag (sensor_msgs/Image or CompressedImage)",
                          setup_make_bag};

}  // namespace
}  // namespace darkslam::app
