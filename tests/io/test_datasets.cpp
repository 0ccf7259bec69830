#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "common/error.h"
#include "io/dataset.h"
#include "io/dataset_writer.h"
#include "io/text.h"
#include "support/test_support.h"

namespace fs = std::filesystem;
using namespace darkslam;
using namespace darkslam::io;

namespace {

cv::Mat pattern(int i, cv::Size size = {64, 48}) {
  cv::Mat m(size, CV_8UC1);
  for (int y = 0; y < m.rows; ++y)
    for (int x = 0; x < m.cols; ++x) m.at<uint8_t>(y, x) = static_cast<uint8_t>((x * 3 + y * 5 + i * 17) % 256);
  return m;
}

std::vector<Frame> read_all(Dataset& d) {
  std::vector<Frame> frames;
  while (auto f = d.next()) frames.push_back(std::move(*f));
  return frames;
}

// Expects `fn` to throw darkslam::Error whose message contains `needle`.
template <typename Fn>
void expect_error(Fn fn, const std::string& needle) {
  try {
    fn();
    ADD_FAILURE() << "no error; expected one containing: " << needle;
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << "message: " << e.what();
  }
}

void make_euroc(const fs::path& root, int n, bool with_gt) {
  const fs::path cam = root / "mav0" / "cam0";
  fs::create_directories(cam / "data");
  std::string csv = "#timestamp [ns],filename\n";
  std::string gt = "#timestamp, p_RS_R_x [m], p_RS_R_y [m], p_RS_R_z [m], q_RS_w [], q_RS_x [], q_RS_y [], q_RS_z []\n";
  for (int i = 0; i < n; ++i) {
    const int64_t t = 1403636579763555584LL + i * 50000000LL;
    cv::imwrite((cam / "data" / (std::to_string(t) + ".png")).string(), pattern(i, {752, 480}));
    csv += std::to_string(t) + "," + std::to_string(t) + ".png\r\n";  // EuRoC files have CRLF
    gt += std::to_string(t) + "," + std::to_string(0.1 * i) + ",0,0,1,0,0,0\n";
  }
  test::write_file(cam / "data.csv", csv);
  test::write_file(cam / "sensor.yaml",
                   "sensor_type: camera\ncomment: VI-Sensor cam0 (MT9M034)\n"
                   "T_BS:\n  cols: 4\n  rows: 4\n  data: [0.0148655429818, -0.999880929698, 0.00414029679422, -0.0216401454975,\n"
                   "         0.999557249008, 0.0149672133247, 0.025715529948, -0.064676986768,\n"
                   "        -0.0257744366974, 0.00375618835797, 0.999660727178, 0.00981073058949,\n"
                   "         0.0, 0.0, 0.0, 1.0]\n"
                   "rate_hz: 20\nresolution: [752, 480]\ncamera_model: pinhole\n"
                   "intrinsics: [458.654, 457.296, 367.215, 248.375]\n"
                   "distortion_model: radial-tangential\n"
                   "distortion_coefficients: [-0.28340811, 0.07395907, 0.00019359, 1.76187114e-05]\n");
  if (with_gt) test::write_file(root / "mav0" / "state_groundtruth_estimate0" / "data.csv", gt);
}

}  // namespace

TEST(TumDataset, SharedFr1Rpy) {
  DARKSLAM_REQUIRE_SHARED();
  const fs::path root = test::shared_dir() / "data" / "tum_fr1_rpy";
  auto d = open_dataset(root.string());
  ASSERT_EQ(d->kind(), DatasetKind::Tum);
  EXPECT_EQ(d->size(), 723u);
  auto* list = dynamic_cast<ImageListDataset*>(d.get());
  ASSERT_NE(list, nullptr);
  EXPECT_EQ(list->entries().front().t_ns, 1305031229528748000LL);
  EXPECT_EQ(list->entries().back().t_ns, 1305031253598121000LL);
  const Frame first = *d->next();
  EXPECT_EQ(first.index, 0u);
  EXPECT_EQ(first.image.size(), cv::Size(640, 480));
  EXPECT_EQ(first.image.type(), CV_8UC1);
  EXPECT_NEAR(first.t_s(), 1305031229.528748, 1e-6);
  const Frame last = list->load(722);
  EXPECT_EQ(last.t_ns, 1305031253598121000LL);

  ASSERT_TRUE(d->ground_truth().has_value());
  const Trajectory& gt = *d->ground_truth();
  EXPECT_EQ(gt.size(), 2742u);
  // Ground truth nearest to the first frame (1305031229.528748) is 1305031229.5332 (4.5 ms away).
  const auto k = nearest_pose(gt, first.t_ns, 20'000'000);
  ASSERT_TRUE(k.has_value());
  EXPECT_EQ(gt[*k].t_ns, 1305031229533200000LL);
  EXPECT_NEAR(gt[*k].T_w_c.translation().x(), 1.2989, 1e-9);
  EXPECT_NEAR(std::abs(gt[*k].T_w_c.quat().w()), 0.4784, 1e-3);  // normalized from the 4-digit file values

  ASSERT_TRUE(d->camera().has_value());
  EXPECT_DOUBLE_EQ(d->camera()->fx, 517.306408);
  EXPECT_EQ(open_dataset("tum:" + root.string())->size(), 723u);
}

TEST(TumDataset, BadInput) {
  test::TempDir dir;
  const fs::path root = dir / "tum";
  fs::create_directories(root / "rgb");
  cv::imwrite((root / "rgb" / "a.png").string(), pattern(0));
  cv::imwrite((root / "rgb" / "b.png").string(), pattern(1));
  cv::imwrite((root / "rgb" / "big.png").string(), pattern(2, {80, 60}));
  test::write_file(root / "rgb" / "broken.png", "not a png");

  test::write_file(root / "rgb.txt", "# timestamp filename\n1.0 rgb/a.png\n0.9 rgb/b.png\n");
  expect_error([&] { open_dataset(root.string()); }, "rgb.txt:3: timestamp 0.900000 does not increase");
  test::write_file(root / "rgb.txt", "1.0 rgb/a.png\n2.0\n");
  expect_error([&] { open_dataset(root.string()); }, "rgb.txt:2: expected 'timestamp filename', got 1 fields");
  test::write_file(root / "rgb.txt", "1.0 rgb/a.png\n2.0 rgb/missing.png\n");
  expect_error([&] { open_dataset(root.string()); }, "rgb.txt:2: image not found");
  test::write_file(root / "rgb.txt", "1.0 rgb/a.png\nabc rgb/b.png\n");
  expect_error([&] { open_dataset(root.string()); }, "rgb.txt:2: expected a timestamp in seconds");

  test::write_file(root / "rgb.txt", "1.0 rgb/a.png\n2.0 rgb/big.png\n");
  auto d = open_dataset(root.string());
  d->next();
  expect_error([&] { d->next(); }, "big.png is 80x60, but the first frame of the sequence is 64x48");

  test::write_file(root / "rgb.txt", "1.0 rgb/a.png\n2.0 rgb/broken.png\n");
  auto d2 = open_dataset(root.string());
  d2->next();
  expect_error([&] { d2->next(); }, "cannot read image");

  DatasetOptions opt;
  opt.expected_size = {640, 480};
  test::write_file(root / "rgb.txt", "1.0 rgb/a.png\n");
  auto d3 = open_dataset(root.string(), opt);
  expect_error([&] { d3->next(); }, "is 64x48, expected 640x480");

  test::write_file(root / "rgb.txt", "1.0 rgb/a.png\n");
  test::write_file(root / "groundtruth.txt", "1.0 0 0 0 0 0 0 1\n1.1 0 0\n");
  expect_error([&] { open_dataset(root.string()); }, "groundtruth.txt:2: expected 8 fields");
}

TEST(DatasetSpec, UnknownPrefixMissingPathAndUnknownLayout) {
  test::TempDir dir;
  expect_error([&] { open_dataset("rosbag2:" + dir.path().string()); }, "unknown dataset type 'rosbag2'");
  // bag: is known (a ROS 1 bag, io/bag.h; or a message that this build cannot read bags).
  expect_error([&] { open_dataset("bag:" + dir.path().string()); },
               bag_support() ? "is not a file" : "built without ROS bag support");
  expect_error([&] { open_dataset("/no/such/dataset"); }, "dataset not found: /no/such/dataset");
  expect_error([&] { open_dataset("tum:/no/such/dataset"); }, "dataset not found: /no/such/dataset");
  fs::create_directories(dir / "empty");
  expect_error([&] { open_dataset((dir / "empty").string()); }, "cannot tell the layout");
  expect_error([&] { open_dataset("tum:" + (dir / "empty").string()); }, "rgb.txt");
  expect_error([&] { open_dataset(""); }, "empty dataset spec");
}

TEST(EurocDataset, LayoutCameraAndGroundTruthInCameraFrame) {
  test::TempDir dir;
  make_euroc(dir.path(), 4, true);
  auto d = open_dataset(dir.path().string());
  ASSERT_EQ(d->kind(), DatasetKind::Euroc);
  EXPECT_EQ(d->size(), 4u);
  const auto frames = read_all(*d);
  ASSERT_EQ(frames.size(), 4u);
  EXPECT_EQ(frames[1].t_ns, 1403636579763555584LL + 50000000LL);
  EXPECT_EQ(frames[0].image.size(), cv::Size(752, 480));
  ASSERT_TRUE(d->camera().has_value());
  EXPECT_DOUBLE_EQ(d->camera()->fx, 458.654);
  EXPECT_DOUBLE_EQ(d->camera()->k1, -0.28340811);
  EXPECT_EQ(d->camera()->width, 752);
  ASSERT_TRUE(d->ground_truth().has_value());
  ASSERT_EQ(d->ground_truth()->size(), 4u);
  // Body at (0.1, 0, 0) with identity rotation: camera at p_b + t_BS.
  const Vec3 p = (*d->ground_truth())[1].T_w_c.translation();
  EXPECT_NEAR(p.x(), 0.1 - 0.0216401454975, 1e-9);
  EXPECT_NEAR(p.y(), -0.064676986768, 1e-9);
  // mav0 itself works too.
  EXPECT_EQ(open_dataset("euroc:" + (dir / "mav0").string())->size(), 4u);

  test::write_file(dir / "mav0/cam0/data.csv", "#timestamp [ns],filename\n1403636579763555584\n");
  expect_error([&] { open_dataset(dir.path().string()); }, "data.csv:2: expected 'timestamp [ns],filename'");
}

TEST(KittiDataset, TimesPosesAndCalib) {
  test::TempDir dir;
  const fs::path seq = dir / "sequences" / "05";
  fs::create_directories(seq / "image_0");
  std::string times, poses;
  for (int i = 0; i < 3; ++i) {
    cv::imwrite((seq / "image_0" / cv::format("%06d.png", i)).string(), pattern(i));
    times += cv::format("%e\n", i * 0.1036224);
    poses += cv::format("1 0 0 %d 0 1 0 0 0 0 1 %d\n", i, 2 * i);
  }
  test::write_file(seq / "times.txt", times);
  test::write_file(seq / "calib.txt", "P0: 7.188560e+02 0.000000e+00 6.071928e+02 0.000000e+00 0.000000e+00 "
                                      "7.188560e+02 1.852157e+02 0.000000e+00 0.000000e+00 0.000000e+00 "
                                      "1.000000e+00 0.000000e+00\n");
  test::write_file(dir / "poses" / "05.txt", poses);
  auto d = open_dataset(seq.string());
  ASSERT_EQ(d->kind(), DatasetKind::Kitti);
  const auto frames = read_all(*d);
  ASSERT_EQ(frames.size(), 3u);
  EXPECT_EQ(frames[2].t_ns, 207244800LL);
  ASSERT_TRUE(d->camera().has_value());
  EXPECT_DOUBLE_EQ(d->camera()->fx, 718.856);
  EXPECT_DOUBLE_EQ(d->camera()->cy, 185.2157);
  ASSERT_TRUE(d->ground_truth().has_value());
  EXPECT_EQ((*d->ground_truth())[2].t_ns, 207244800LL);
  EXPECT_DOUBLE_EQ((*d->ground_truth())[2].T_w_c.translation().z(), 4.0);

  test::write_file(dir / "poses" / "05.txt", poses + poses);
  expect_error([&] { open_dataset(seq.string()); }, "05.txt:4: more poses than timestamps (3)");
}

TEST(FolderDataset, NaturalOrderAndFps) {
  test::TempDir dir;
  for (int i : {10, 2, 1}) cv::imwrite((dir / (std::to_string(i) + ".png")).string(), pattern(i));
  test::write_file(dir / "notes.txt", "ignored");
  expect_error([&] { open_dataset(dir.path().string()); }, "give the frame rate with --fps");
  DatasetOptions opt;
  opt.fps = 20;
  auto d = open_dataset("folder:" + dir.path().string(), opt);
  const auto frames = read_all(*d);
  ASSERT_EQ(frames.size(), 3u);
  EXPECT_EQ(frames[0].path.filename(), "1.png");
  EXPECT_EQ(frames[1].path.filename(), "2.png");
  EXPECT_EQ(frames[2].path.filename(), "10.png");
  EXPECT_EQ(frames[2].t_ns, 100'000'000);
  EXPECT_FALSE(d->ground_truth().has_value());
  d->rewind();
  EXPECT_EQ(d->next()->index, 0u);
}

TEST(VideoDataset, ContainerTimestampsAndFpsOverride) {
  test::TempDir dir;
  const fs::path file = dir / "clip.avi";
  {
    cv::VideoWriter w(file.string(), cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 25.0, cv::Size(64, 48), true);
    ASSERT_TRUE(w.isOpened()) << "OpenCV cannot write MJPG .avi";
    for (int i = 0; i < 10; ++i) {
      cv::Mat bgr;
      cv::cvtColor(pattern(i), bgr, cv::COLOR_GRAY2BGR);
      w.write(bgr);
    }
  }
  DatasetOptions gray;
  gray.color = ColorMode::Gray;
  auto d = open_dataset(file.string(), gray);
  ASSERT_EQ(d->kind(), DatasetKind::Video);
  const auto frames = read_all(*d);
  ASSERT_EQ(frames.size(), 10u);
  EXPECT_EQ(frames[0].image.channels(), 1);
  EXPECT_EQ(frames[0].image.size(), cv::Size(64, 48));
  EXPECT_NEAR(frames[0].t_s(), 0.0, 1e-6);
  EXPECT_NEAR(frames[5].t_s(), 0.2, 1e-3);
  for (size_t i = 1; i < frames.size(); ++i) EXPECT_GT(frames[i].t_ns, frames[i - 1].t_ns);

  DatasetOptions fps;
  fps.fps = 10;
  auto d2 = open_dataset("video:" + file.string(), fps);
  const auto frames2 = read_all(*d2);
  EXPECT_NEAR(frames2[5].t_s(), 0.5, 1e-9);
  d2->rewind();
  EXPECT_EQ(d2->next()->index, 0u);

  test::write_file(dir / "fake.mp4", "not a video");
  expect_error([&] { open_dataset((dir / "fake.mp4").string()); }, "cannot open video");
}

TEST(DatasetWriter, KeepsLayoutAndMetadata) {
  test::TempDir dir;
  make_euroc(dir / "in", 3, true);
  auto d = open_dataset((dir / "in").string());
  {
    DatasetWriter w(*d, dir / "out");
    while (auto f = d->next()) {
      cv::Mat inv = 255 - f->image;
      w.write(*f, inv);
    }
    w.finish();
  }
  auto out = open_dataset((dir / "out").string());
  ASSERT_EQ(out->kind(), DatasetKind::Euroc);
  EXPECT_EQ(out->size(), 3u);
  ASSERT_TRUE(out->ground_truth().has_value());
  EXPECT_EQ(out->ground_truth()->size(), 3u);
  d->rewind();
  const Frame a = *d->next(), b = *out->next();
  EXPECT_EQ(a.t_ns, b.t_ns);
  EXPECT_EQ(cv::norm(255 - a.image, b.image, cv::NORM_INF), 0.0);
  // No temporary files left behind.
  for (const auto& e : fs::recursive_directory_iterator(dir / "out")) {
    EXPECT_EQ(e.path().filename().string().find(".tmp-"), std::string::npos) << e.path();
  }
  expect_error([&] { DatasetWriter w(*d, dir / "in"); }, "is the input dataset itself");
}

TEST(DatasetWriter, VideoBecomesTumLayout) {
  test::TempDir dir;
  const fs::path file = dir / "clip.avi";
  {
    cv::VideoWriter w(file.string(), cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 10.0, cv::Size(64, 48), false);
    ASSERT_TRUE(w.isOpened());
    for (int i = 0; i < 4; ++i) w.write(pattern(i));
  }
  auto d = open_dataset(file.string());
  DatasetWriter w(*d, dir / "out");
  std::vector<int64_t> stamps;
  while (auto f = d->next()) {
    w.write(*f, f->image);
    stamps.push_back(f->t_ns);
  }
  w.finish();
  auto out = open_dataset((dir / "out").string());
  ASSERT_EQ(out->kind(), DatasetKind::Tum);
  ASSERT_EQ(out->size(), 4u);
  const auto frames = read_all(*out);
  for (size_t i = 0; i < frames.size(); ++i) EXPECT_EQ(frames[i].t_ns, stamps[i]);
}
