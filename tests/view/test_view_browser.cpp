// The viewer in a real browser (headless Chromium, Debian package chromium, which
// scripts/install-deps installs: without it these tests fail rather than skip): the counts the
// page says it drew equal the counts in the files, the picture is not empty, and a live run's
// page follows the frames.
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <fstream>
#include <sstream>
#include <thread>

#include "background.h"
#include "io/text.h"
#include "io/trajectory.h"
#include "synthetic_run.h"
#include "view/browser.h"

namespace fs = std::filesystem;
using namespace darkslam;

namespace {

std::string exe() { return test::darkslam_exe().string(); }
std::string tum() { return (test::shared_dir() / "data" / "tum_fr1_rpy").string(); }

// The page's own account of what it drew (window.darkslamViewer, written into the DOM).
nlohmann::json page_summary(const std::string& url) {
  const std::string dom = view::dump_dom(url, view::BrowserOptions{});
  const size_t open = dom.find("<pre id=\"viewer-summary\">");
  if (open == std::string::npos) return {{"error", "no viewer-summary in the page: " + dom.substr(0, 400)}};
  const size_t from = dom.find('>', open) + 1;
  std::string text = dom.substr(from, dom.find("</pre>", from) - from);
  for (auto [entity, c] : {std::pair{"&quot;", "\""}, {"&lt;", "<"}, {"&gt;", ">"}, {"&amp;", "&"}}) {
    for (size_t p; (p = text.find(entity)) != std::string::npos;) text.replace(p, std::string(entity).size(), c);
  }
  return nlohmann::json::parse(text);
}

// A picture with something drawn: several distinct colours, not one background.
void expect_not_empty(const fs::path& png) {
  const cv::Mat image = cv::imread(png.string());
  ASSERT_FALSE(image.empty()) << png;
  cv::Scalar mean, stddev;
  cv::meanStdDev(image, mean, stddev);
  EXPECT_GT(stddev[0] + stddev[1] + stddev[2], 3.0) << "a single colour: " << png;
}

size_t lines(const fs::path& trajectory) { return io::read_trajectory(trajectory, io::TrajectoryFormat::Tum).size(); }

// `darkslam view DIR ARGS` on any free port; the page's summary.
nlohmann::json view_summary(const fs::path& dir, const std::string& args, const fs::path& log) {
  test::Background server(exe() + " view " + dir.string() + " --listen 127.0.0.1:0 " + args, log);
  const auto port = server.wait_for_port(std::chrono::seconds(60));
  if (!port) return {{"error", "darkslam view did not start: " + server.output()}};
  return page_summary(fmt::format("http://127.0.0.1:{}/", *port));
}

}  // namespace

TEST(ViewBrowser, ChromiumIsInstalled) { EXPECT_NO_THROW(view::find_chromium()) << "scripts/install-deps installs it"; }

TEST(ViewBrowser, SyntheticRunPageDrawsWhatTheFilesHold) {
  test::TempDir dir;
  const auto run = test::write_synthetic_run(dir / "run");
  const nlohmann::json s = view_summary(run.dir, "--gt " + run.gt.string(), dir / "view.log");
  ASSERT_TRUE(s.value("ready", false)) << s.dump();
  EXPECT_EQ(s["mode"], "finished");
  EXPECT_EQ(s["poses"], lines(run.dir / "trajectory.txt"));
  EXPECT_EQ(s["keyframes"], lines(run.dir / "keyframes.txt"));
  EXPECT_EQ(s["gt"], lines(run.gt));
  EXPECT_EQ(s["points"], 0);
  EXPECT_EQ(s["frames"], test::SyntheticRun::kFrames);
}

TEST(ViewBrowser, SnapshotWritesAPictureThatIsNotEmpty) {
  test::TempDir dir;
  const auto run = test::write_synthetic_run(dir / "run");
  const fs::path png = dir / "view.png";
  const auto r = test::run_command(exe() + " view " + run.dir.string() + " --gt " + run.gt.string() +
                                   " --snapshot " + png.string() + " --size 800x500");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("wrote " + png.string()), std::string::npos) << r.output;
  expect_not_empty(png);
  for (const auto& e : fs::directory_iterator(dir.path())) {
    EXPECT_EQ(e.path().string().find(".tmp"), std::string::npos) << "temporary left: " << e.path();
  }
}

TEST(ViewBrowser, FinishedTumRunWithMapAndGroundTruth) {
  DARKSLAM_REQUIRE_SHARED();
  test::TempDir dir;
  const fs::path out = dir / "out";
  auto r = test::run_command(exe() + " run --dataset tum:" + tum() + " --max-frames 100 --no-mapping-thread --seed 1 -q"
                             " --out " + out.string() + " --save-map " + (out / "map.dsm").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto summary = nlohmann::json::parse(io::read_file(out / "summary.json"));
  const nlohmann::json s = view_summary(out, "--gt " + tum() + "/groundtruth.txt", dir / "view.log");
  ASSERT_TRUE(s.value("ready", false)) << s.dump();
  EXPECT_EQ(s["poses"], lines(out / "trajectory.txt"));
  EXPECT_EQ(s["keyframes"], lines(out / "keyframes.txt"));
  EXPECT_GT(s["poses"].get<int>(), 10);
  EXPECT_EQ(s["points"], summary["saved_map"]["points"]) << "the saved map's points";
  EXPECT_GT(s["points"].get<int>(), 100);
  EXPECT_GT(s["edges"]["covisibility"].get<int>(), 0);
  EXPECT_GT(s["gt"].get<int>(), 0);
  EXPECT_EQ(s["frames"], 100);

  const fs::path png = dir / "view.png";
  r = test::run_command(exe() + " view " + out.string() + " --gt " + tum() + "/groundtruth.txt --snapshot " +
                        png.string() + " --size 800x500");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  expect_not_empty(png);
}

// A live source (GStreamer plays fr1_rpy at 10 Hz, as a camera would deliver it: the run lasts
// as long as the test looks, 73 s at most) and `darkslam run --view`: the page follows it.
TEST(ViewBrowser, LiveRunPageFollowsTheFrames) {
  DARKSLAM_REQUIRE_SHARED();
  test::TempDir dir;
  fs::create_directories(dir / "frames");  // multifilesrc reads numbered names: links to the frames
  std::ifstream list(tum() + "/rgb.txt");
  std::string line;
  int n = 0;
  while (std::getline(list, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream in(line);
    std::string t, rel;
    in >> t >> rel;
    fs::create_symlink(fs::path(tum()) / rel, dir / "frames" / fmt::format("{:06d}.png", n++));
  }
  const std::string source = fmt::format(
      "gst:multifilesrc location={}/%06d.png index=0 stop-index={} caps=image/png,framerate=10/1 ! pngdec ! "
      "videoconvert ! video/x-raw,format=GRAY8 ! appsink sync=true",
      (dir / "frames").string(), n - 1);
  test::Background run(exe() + " run --dataset '" + source + "' --config " + tum() + "/camera.yaml --seed 1 -q --out " +
                           (dir / "out").string() + " --view 127.0.0.1:0",
                       dir / "run.log");
  const auto port = run.wait_for_port(std::chrono::seconds(60));
  ASSERT_TRUE(port) << run.output();
  // The page follows 5 streamed updates, then lets the browser finish (?updates=5).
  const std::string url = fmt::format("http://127.0.0.1:{}/?updates=5", *port);
  const nlohmann::json first = page_summary(url);
  ASSERT_TRUE(first.value("ready", false)) << first.dump() << "\n" << run.output();
  std::this_thread::sleep_for(std::chrono::seconds(1));
  ASSERT_TRUE(run.running()) << "the run ended before the second look: " << run.output();
  nlohmann::json second = page_summary(url);
  // The frame's two images come from the run's encoder thread; on a loaded machine they can miss
  // the browser's time budget (5 s of virtual time), so look again, up to twice, while the run goes.
  for (int again = 0; again < 2 && second.value("ready", false) && run.running() &&
                      (second["images"]["raw"] == 0 || second["images"]["enhanced"] == 0);
       ++again)
    second = page_summary(url);
  ASSERT_TRUE(second.value("ready", false)) << second.dump() << "\n" << run.output();
  EXPECT_EQ(second["mode"], "live");
  ASSERT_TRUE(first["frame"].is_number() && second["frame"].is_number()) << first.dump() << "\n" << second.dump();
  EXPECT_GT(second["frame"].get<int>(), first["frame"].get<int>()) << first.dump() << "\n" << second.dump();
  EXPECT_EQ(first["streamed"], 5) << "updates streamed over /events: " << first.dump();
  EXPECT_EQ(second["streamed"], 5) << second.dump();
  EXPECT_NE(second["state"], nullptr);
  // The current frame: its keypoints (some tracked) over its two images, as served.
  EXPECT_GT(second["keypoints"].get<int>(), 100) << second.dump();
  if (second["state"] == "OK") {
    EXPECT_GT(second["inliers"].get<int>(), 0) << second.dump();
  }
  EXPECT_EQ(second["images"]["raw"], 640) << second.dump();
  EXPECT_EQ(second["images"]["enhanced"], 640) << second.dump();
  const auto status = run.stop(std::chrono::seconds(120));  // as Ctrl-C: the outputs are written
  ASSERT_TRUE(status) << "the run did not end";
  EXPECT_EQ(*status, 0) << run.output();
  EXPECT_TRUE(fs::exists(dir / "out" / "summary.json")) << run.output();
  EXPECT_NE(run.output().find("viewer: "), std::string::npos);
}
