// ROS 1 bags (io/bag.h): bags written from the shared TUM sequence read back frame for frame,
// ground truth through bag-gt, the same trajectory from bag: as from the TUM folder, and bad
// input (not a bag, a missing topic, an unsupported encoding, ambiguous topics).
#include <gtest/gtest.h>

#include <algorithm>
#include <functional>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "bag_fixtures.h"
#include "io/bag.h"
#include "io/dataset.h"
#include "io/text.h"
#include "io/trajectory.h"
#include "support/test_support.h"

namespace fs = std::filesystem;
using namespace darkslam;

namespace {

std::string exe() { return test::darkslam_exe().string(); }
fs::path tum() { return test::shared_dir() / "data" / "tum_fr1_rpy"; }

// The first `n` frames of fr1_rpy written to `bag` with `encoding`.
void make_bag(const fs::path& bag, const std::string& encoding, size_t n) {
  auto tum_dataset = io::open_dataset("tum:" + tum().string());
  io::BagWriteOptions o;
  o.encoding = encoding;
  o.max_frames = n;
  ASSERT_EQ(io::write_bag(*tum_dataset, bag, o).frames, n);
}

void expect_error(const std::function<void()>& f, const std::vector<std::string>& needles) {
  const std::string message = test::error_message(f);
  for (const auto& needle : needles) EXPECT_NE(message.find(needle), std::string::npos) << message;
}

}  // namespace

TEST(BagDataset, FramesTimestampsAndGroundTruthOfTheTumFolderItWasWrittenFrom) {
  DARKSLAM_REQUIRE_SHARED();
  test::TempDir dir;
  // fr1_rpy's PNGs are gray: auto writes mono8, rgb8 and bgr8 three equal channels.
  for (const std::string encoding : {"auto", "rgb8", "bgr8", "png"}) {
    const fs::path bag = dir / (encoding + ".bag");
    make_bag(bag, encoding, 12);
    auto from_tum = io::open_dataset("tum:" + tum().string());
    auto from_bag = io::open_dataset("bag:" + bag.string());  // the only image topic
    EXPECT_EQ(from_bag->kind(), io::DatasetKind::Bag);
    EXPECT_EQ(from_bag->size(), 12u);
    for (size_t k = 0; k < 12; ++k) {
      auto a = from_tum->next();
      auto b = from_bag->next();
      ASSERT_TRUE(a && b) << encoding << " frame " << k;
      EXPECT_EQ(a->t_ns, b->t_ns) << encoding << " frame " << k;
      if (encoding == "rgb8" || encoding == "bgr8") cv::cvtColor(a->image, a->image, cv::COLOR_GRAY2BGR);
      ASSERT_EQ(a->image.type(), b->image.type()) << encoding;
      EXPECT_EQ(cv::norm(a->image, b->image, cv::NORM_INF), 0.0) << encoding << " frame " << k;
    }
    EXPECT_FALSE(from_bag->next());
    from_bag->rewind();
    EXPECT_EQ(from_bag->next()->t_ns, io::open_dataset("tum:" + tum().string())->next()->t_ns);
    // The ground truth within a second of the frames, pose for pose.
    ASSERT_TRUE(from_bag->ground_truth()) << encoding;
    const io::Trajectory& gt_tum = *from_tum->ground_truth();
    const io::Trajectory& gt_bag = *from_bag->ground_truth();
    ASSERT_GT(gt_bag.size(), 10u);
    auto first = std::find_if(gt_tum.begin(), gt_tum.end(), [&](const auto& p) { return p.t_ns == gt_bag[0].t_ns; });
    ASSERT_NE(first, gt_tum.end());
    for (size_t i = 0; i < gt_bag.size(); ++i) {
      const auto& p = *(first + static_cast<long>(i));
      ASSERT_EQ(p.t_ns, gt_bag[i].t_ns);
      EXPECT_LT((p.T_w_c.translation() - gt_bag[i].T_w_c.translation()).norm(), 1e-12);
      EXPECT_LT(p.T_w_c.quat().angularDistance(gt_bag[i].T_w_c.quat()), 1e-9);
    }
  }
  // rgb8 read as gray; a .bag path is detected.
  io::DatasetOptions gray;
  gray.color = io::ColorMode::Gray;
  auto mono = io::open_dataset((dir / "rgb8.bag").string(), gray);
  EXPECT_EQ(cv::norm(mono->next()->image, io::open_dataset("tum:" + tum().string())->next()->image, cv::NORM_INF), 0.0);
}

TEST(BagDataset, BadInputNamesTheFileTopicOrEncoding) {
  test::TempDir dir;
  test::write_file(dir / "text.bag", "not a bag\n");
  expect_error([&] { io::open_dataset("bag:" + (dir / "text.bag").string()); }, {"text.bag", "is not a ROS 1 bag"});
  expect_error([&] { io::open_dataset((dir / "missing.bag").string()); }, {"missing.bag"});
  expect_error([&] { io::open_dataset("bag:" + (dir / "missing.bag").string() + ":/cam"); }, {"missing.bag"});

  test::write_image_bag(dir / "two.bag", {"/left", "/right"}, "mono8", 2);
  expect_error([&] { io::open_dataset("bag:" + (dir / "two.bag").string()); },
               {"two.bag", "has 2 image topics", "/left", "/right", "name one"});
  EXPECT_EQ(io::open_dataset("bag:" + (dir / "two.bag").string() + ":/right")->size(), 2u);
  expect_error([&] { io::open_dataset("bag:" + (dir / "two.bag").string() + ":/centre"); },
               {"two.bag", "has no topic /centre", "/left (sensor_msgs/Image, 2 messages)"});

  test::write_pose_bag(dir / "poses.bag", 3);
  expect_error([&] { io::open_dataset("bag:" + (dir / "poses.bag").string()); },
               {"poses.bag", "has no image topic", "/pose (geometry_msgs/PoseStamped"});
  expect_error([&] { io::open_dataset("bag:" + (dir / "poses.bag").string() + ":/pose"); },
               {"topic /pose", "is geometry_msgs/PoseStamped, not sensor_msgs/Image or sensor_msgs/CompressedImage"});

  test::write_image_bag(dir / "depth.bag", {"/depth"}, "16UC1", 2);
  auto depth = io::open_dataset("bag:" + (dir / "depth.bag").string());
  expect_error([&] { depth->next(); }, {"depth.bag topic /depth message 0", "unsupported image encoding '16UC1'"});
}

TEST(BagPoses, PoseStampedAndTfChildFrames) {
  test::TempDir dir;
  test::write_pose_bag(dir / "poses.bag", 4);
  const io::Trajectory poses = io::read_bag_poses(dir / "poses.bag", "");
  ASSERT_EQ(poses.size(), 4u);
  EXPECT_EQ(poses[3].t_ns, 1'300'000'000);
  EXPECT_DOUBLE_EQ(poses[3].T_w_c.translation().x(), 3.0);

  test::write_tf_bag(dir / "tf.bag", 5);
  expect_error([&] { io::read_bag_poses(dir / "tf.bag", "/tf"); }, {"/tf", "several frames (camera, kinect)", "--child-frame"});
  expect_error([&] { io::read_bag_poses(dir / "tf.bag", "/tf", "base"); }, {"no transform to frame 'base'", "camera, kinect"});
  const io::Trajectory kinect = io::read_bag_poses(dir / "tf.bag", "/tf", "kinect");
  ASSERT_EQ(kinect.size(), 5u);
  EXPECT_DOUBLE_EQ(kinect[4].T_w_c.translation().x(), 4.0);

  test::write_image_bag(dir / "images.bag", {"/cam"}, "mono8", 1);
  expect_error([&] { io::read_bag_poses(dir / "images.bag", ""); }, {"images.bag", "has no pose topic"});
}

TEST(BagCli, BagGtWritesTheTumGroundTruthAndErrorsExitOne) {
  DARKSLAM_REQUIRE_SHARED();
  test::TempDir dir;
  const fs::path bag = dir / "rpy.bag";
  auto r = test::run_command(exe() + " make-bag --dataset " + tum().string() + " --max-frames 30 --out " + bag.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("30 frames on /camera/image_raw as mono8, ground truth on /groundtruth"), std::string::npos)
      << r.output;
  r = test::run_command(exe() + " bag-gt " + bag.string() + " --out " + (dir / "gt.txt").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const io::Trajectory gt = io::read_trajectory(dir / "gt.txt", io::TrajectoryFormat::Tum);
  const io::Trajectory tum_gt = io::read_trajectory(tum() / "groundtruth.txt", io::TrajectoryFormat::Tum);
  ASSERT_GT(gt.size(), 100u);  // ground truth at 100 Hz over 1 s + 30 frames + 1 s
  for (const auto& p : gt) {
    const auto k = io::nearest_pose(tum_gt, p.t_ns, 0);
    ASSERT_TRUE(k);
    EXPECT_LT((tum_gt[*k].T_w_c.translation() - p.T_w_c.translation()).norm(), 1e-4);  // 4 decimals in the file
  }

  test::write_file(dir / "text.bag", "not a bag\n");
  r = test::run_command(exe() + " bag-gt " + (dir / "text.bag").string() + " --out " + (dir / "x.txt").string());
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("text.bag is not a ROS 1 bag"), std::string::npos) << r.output;
  r = test::run_command(exe() + " bag-gt " + bag.string() + " --topic /camera/image_raw --out " + (dir / "x.txt").string());
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("is sensor_msgs/Image, not geometry_msgs/PoseStamped"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(dir / "x.txt"));
  r = test::run_command(exe() + " make-bag --dataset " + tum().string() + " --encoding yuv --out " + (dir / "y.bag").string());
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("unknown bag image encoding 'yuv'"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(dir / "y.bag"));
}

// The acceptance test of issue 25: `darkslam run --dataset bag:` gives the trajectory of the
// TUM folder the bag was written from, byte for byte (inline mapping, one seed).
TEST(BagCli, RunOnTheBagIsBitIdenticalToTheRunOnTheTumFolder) {
  DARKSLAM_REQUIRE_SHARED();
  test::TempDir dir;
  const fs::path bag = dir / "rpy.bag";
  make_bag(bag, "auto", 200);
  const std::string common = " --config " + (tum() / "camera.yaml").string() +
                             " --no-mapping-thread --seed 7 --max-frames 200 -q --out ";
  auto a = test::run_command(exe() + " run --dataset tum:" + tum().string() + common + (dir / "tum").string());
  ASSERT_EQ(a.exit_code, 0) << a.output;
  auto b = test::run_command(exe() + " run --dataset bag:" + bag.string() + ":/camera/image_raw" + common +
                             (dir / "bag").string());
  ASSERT_EQ(b.exit_code, 0) << b.output;
  const std::string traj_tum = io::read_file(dir / "tum" / "trajectory.txt");
  EXPECT_GT(io::read_trajectory(dir / "tum" / "trajectory.txt", io::TrajectoryFormat::Tum).size(), 100u);
  EXPECT_EQ(traj_tum, io::read_file(dir / "bag" / "trajectory.txt"));
  EXPECT_EQ(io::read_file(dir / "tum" / "states.txt"), io::read_file(dir / "bag" / "states.txt"));

  // Bad input: exit 1, the message names it, no output folder left half-written.
  test::write_file(dir / "text.bag", "not a bag\n");
  auto c = test::run_command(exe() + " run --dataset bag:" + (dir / "text.bag").string() + common + (dir / "c").string());
  EXPECT_EQ(c.exit_code, 1) << c.output;
  EXPECT_NE(c.output.find("text.bag is not a ROS 1 bag"), std::string::npos) << c.output;
  auto d = test::run_command(exe() + " run --dataset bag:" + bag.string() + ":/nope" + common + (dir / "d").string());
  EXPECT_EQ(d.exit_code, 1) << d.output;
  EXPECT_NE(d.output.find("has no topic /nope (its topics: /camera/image_raw (sensor_msgs/Image, 200 messages)"),
            std::string::npos)
      << d.output;
  EXPECT_FALSE(fs::exists(dir / "c" / "trajectory.txt"));
  EXPECT_FALSE(fs::exists(dir / "d" / "trajectory.txt"));
}
