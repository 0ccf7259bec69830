// darkslam enhance, run as a user would.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <nlohmann/json.hpp>

#include "enhance/enhancer.h"
#include "io/dataset.h"
#include "io/text.h"
#include "support/test_support.h"

namespace fs = std::filesystem;
using namespace darkslam;
using ::testing::HasSubstr;

namespace {

cv::Mat frame(int i) {
  cv::Mat m(24, 32, CV_8UC1);
  for (int y = 0; y < m.rows; ++y)
    for (int x = 0; x < m.cols; ++x) m.at<uint8_t>(y, x) = static_cast<uint8_t>((x + 2 * y + 5 * i) % 40);
  return m;
}

cv::Mat enhanced(const std::string& spec, const cv::Mat& in) {
  enhance::EnhanceOutput out;
  enhance::make_enhancer(spec)->apply(in, out);
  return out.gray.clone();
}

std::string exe() { return test::darkslam_exe().string(); }

}  // namespace

TEST(EnhanceCli, ListsEveryMethod) {
  const auto r = test::run_command(exe() + " enhance --list");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  for (const auto& m : enhance::list_methods()) {
    EXPECT_THAT(r.output, HasSubstr(m.name));
    if (!m.parameters.empty()) {
      EXPECT_THAT(r.output, HasSubstr(m.parameters));
    }
  }
}

TEST(EnhanceCli, OneImage) {
  test::TempDir dir;
  cv::imwrite((dir / "dark.png").string(), frame(0));
  const auto r = test::run_command(exe() + " enhance --enhancer gamma:2 --in " + (dir / "dark.png").string() +
                                   " --out " + (dir / "out").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const cv::Mat written = cv::imread((dir / "out" / "dark.png").string(), cv::IMREAD_UNCHANGED);
  ASSERT_FALSE(written.empty());
  EXPECT_EQ(cv::norm(written, enhanced("gamma:2", frame(0)), cv::NORM_INF), 0);
}

TEST(EnhanceCli, TumDatasetKeepsItsLayout) {
  test::TempDir dir;
  const fs::path in = dir / "seq";
  std::string rgb = "# timestamp filename\n";
  for (int i = 0; i < 3; ++i) {
    const std::string name = "rgb/" + std::to_string(100 + i) + ".500000.png";
    fs::create_directories(in / "rgb");
    cv::imwrite((in / name).string(), frame(i));
    rgb += std::to_string(100 + i) + ".500000 " + name + "\n";
  }
  test::write_file(in / "rgb.txt", rgb);
  test::write_file(in / "groundtruth.txt", "100.5 0 0 0 0 0 0 1\n101.5 1 0 0 0 0 0 1\n102.5 2 0 0 0 0 0 1\n");
  const auto r = test::run_command(exe() + " enhance --enhancer clahe:clip=3+denoise=bilateral --in " + in.string() +
                                   " --out " + (dir / "out").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(io::read_file(dir / "out" / "rgb.txt"), rgb);
  EXPECT_EQ(io::read_file(dir / "out" / "groundtruth.txt"), io::read_file(in / "groundtruth.txt"));
  for (int i = 0; i < 3; ++i) {
    const cv::Mat written = cv::imread((dir / "out" / "rgb" / (std::to_string(100 + i) + ".500000.png")).string(),
                                       cv::IMREAD_UNCHANGED);
    ASSERT_FALSE(written.empty());
    EXPECT_EQ(cv::norm(written, enhanced("clahe:clip=3+denoise=bilateral", frame(i)), cv::NORM_INF), 0);
  }
}

// A live source is written as a TUM layout, so `enhance --enhancer none` records a camera; an
// endless one (a test pattern) is stopped with Ctrl-C and what was read is all written.
TEST(EnhanceCli, RecordsALiveSourceUntilCtrlC) {
  test::TempDir dir;
  test::write_file(dir / "record.sh",
                   exe() + " enhance --enhancer none --in 'gst:videotestsrc is-live=true pattern=ball ! "
                           "video/x-raw,width=64,height=48,framerate=30/1 ! videoconvert ! "
                           "video/x-raw,format=GRAY8 ! appsink' --out " + (dir / "rec").string() +
                       " &\npid=$!\nsleep 2\nkill -INT $pid\nwait $pid\n");
  const auto r = test::run_command("sh " + (dir / "record.sh").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  auto recorded = io::open_dataset((dir / "rec").string());
  EXPECT_EQ(recorded->kind(), io::DatasetKind::Tum);
  EXPECT_GT(recorded->size(), 10u) << r.output;
  int64_t last_t_ns = 0;
  while (auto f = recorded->next()) {
    EXPECT_EQ(f->image.size(), cv::Size(64, 48));
    EXPECT_GT(f->t_ns, last_t_ns);
    last_t_ns = f->t_ns;
  }
}

// --json (what darkslam bench uses to enhance a sequence once).
TEST(EnhanceCli, DatasetWithTimingJson) {
  test::TempDir dir;
  const fs::path in = dir / "seq";
  std::string rgb = "# timestamp filename\n";
  fs::create_directories(in / "rgb");
  for (int i = 0; i < 4; ++i) {
    const std::string name = "rgb/" + std::to_string(100 + i) + ".500000.png";
    cv::imwrite((in / name).string(), frame(i));
    rgb += std::to_string(100 + i) + ".500000 " + name + "\n";
  }
  test::write_file(in / "rgb.txt", rgb);
  auto r = test::run_command(exe() + " enhance --enhancer gamma:2 --gray --in " + in.string() +
                             " --out " + (dir / "out").string() + " --json " + (dir / "e.json").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(io::read_file(dir / "out" / "rgb.txt"), rgb);
  const auto j = nlohmann::json::parse(io::read_file(dir / "e.json"));
  EXPECT_EQ(j.at("frames"), 4);
  EXPECT_EQ(j.at("gray"), true);
  EXPECT_EQ(j.at("enhancer"), "gamma:g=2");
  EXPECT_GE(j.at("enhance_ms").at("median").get<double>(), 0.0);

  cv::imwrite((dir / "one.png").string(), frame(0));
  r = test::run_command(exe() + " enhance --enhancer gamma:2 --in " + (dir / "one.png").string() + " --out " +
                        (dir / "o2").string() + " --json " + (dir / "x.json").string());
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_THAT(r.output, HasSubstr("--json needs a dataset"));
}

TEST(EnhanceCli, FolderOfImages) {
  test::TempDir dir;
  fs::create_directories(dir / "imgs");
  cv::Mat small;
  cv::resize(frame(1), small, {16, 10});
  cv::imwrite((dir / "imgs" / "a.png").string(), small);  // photos of different sizes are fine
  cv::imwrite((dir / "imgs" / "b.png").string(), frame(2));
  const auto r = test::run_command(exe() + " enhance --enhancer hist --in " + (dir / "imgs").string() + " --out " +
                                   (dir / "out").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const cv::Mat b = cv::imread((dir / "out" / "b.png").string(), cv::IMREAD_UNCHANGED);
  ASSERT_FALSE(b.empty());
  EXPECT_EQ(cv::norm(b, enhanced("hist", frame(2)), cv::NORM_INF), 0);
  EXPECT_EQ(cv::imread((dir / "out" / "a.png").string(), cv::IMREAD_UNCHANGED).size(), cv::Size(16, 10));
}

TEST(EnhanceCli, LearnedModelWithModelsDir) {
  DARKSLAM_REQUIRE_SHARED();
  test::TempDir dir;
  cv::imwrite((dir / "dark.png").string(), frame(3));
  const std::string base = exe() + " enhance --enhancer sci:easy --in " + (dir / "dark.png").string();
  auto r = test::run_command(base + " --out " + (dir / "c").string() + " --models " +
                             (test::shared_dir() / "models").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(cv::imread((dir / "c" / "dark.png").string(), cv::IMREAD_UNCHANGED).channels(), 3);
  r = test::run_command(base + " --gray --out " + (dir / "g").string() + " --models " +
                        (test::shared_dir() / "models").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(cv::imread((dir / "g" / "dark.png").string(), cv::IMREAD_UNCHANGED).channels(), 1);
  // The environment variable, and a clear error for a wrong folder.
  r = test::run_command("DARKSLAM_MODELS=" + (test::shared_dir() / "models").string() + " " + base + " --out " +
                        (dir / "e").string());
  EXPECT_EQ(r.exit_code, 0) << r.output;
  r = test::run_command(base + " --out " + (dir / "x").string() + " --models " + (dir / "nowhere").string());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.output, HasSubstr("sci_easy.json does not exist"));
}

TEST(EnhanceCli, Errors) {
  test::TempDir dir;
  cv::imwrite((dir / "dark.png").string(), frame(0));
  auto r = test::run_command(exe() + " enhance --enhancer gamma:x --in " + (dir / "dark.png").string() + " --out " +
                             (dir / "out").string());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.output, HasSubstr("parameter g of gamma"));
  r = test::run_command(exe() + " enhance --in " + (dir / "dark.png").string());
  EXPECT_EQ(r.exit_code, 2);
  r = test::run_command(exe() + " enhance --enhancer none --in " + (dir / "missing").string() + " --out " +
                        (dir / "out").string());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.output, HasSubstr("not found"));
}
