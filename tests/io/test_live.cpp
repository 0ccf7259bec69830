// Live sources (io/dataset_live.cpp) through GStreamer pipelines that need no hardware:
// videotestsrc stands in for a camera. The pipelines use Debian's gstreamer1.0-plugins-base
// (scripts/install-deps).
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <chrono>
#include <thread>
#include <vector>

#include "common/error.h"
#include "common/interrupt.h"
#include "io/dataset.h"
#include "support/test_support.h"

using namespace darkslam;
using namespace darkslam::io;

namespace {

std::string test_source(int frames, int fps) {
  return fmt::format("gst:videotestsrc is-live=true pattern=ball num-buffers={} ! "
                     "video/x-raw,width=64,height=48,framerate={}/1 ! videoconvert ! video/x-raw,format=GRAY8 ! appsink",
                     frames, fps);
}

int64_t now_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch())
      .count();
}

}  // namespace

TEST(LiveSource, FramesArriveInOrderStampedByTheSystemClock) {
  const int64_t before = now_ns();
  auto d = open_dataset(test_source(20, 50));
  ASSERT_EQ(d->kind(), DatasetKind::Live);
  EXPECT_TRUE(d->is_stream());
  EXPECT_EQ(d->size(), 0u);
  std::vector<Frame> frames;
  while (auto f = d->next()) frames.push_back(std::move(*f));
  ASSERT_FALSE(frames.empty());
  EXPECT_EQ(frames.size() + d->frames_dropped(), 20u) << "every frame delivered is either returned or dropped";
  EXPECT_EQ(frames[0].image.size(), cv::Size(64, 48));
  EXPECT_EQ(frames[0].image.channels(), 1);
  EXPECT_GE(frames.front().t_ns, before);
  EXPECT_LE(frames.back().t_ns, now_ns());
  for (size_t i = 1; i < frames.size(); ++i) {
    EXPECT_GT(frames[i].t_ns, frames[i - 1].t_ns);
    EXPECT_GT(frames[i].index, frames[i - 1].index);
  }
  EXPECT_THROW(d->rewind(), Error);
}

// A reader slower than the camera gets the newest frame each time; the ones it could not take
// are counted, and frame numbers keep the camera's count (gaps where frames were dropped).
TEST(LiveSource, ASlowReaderGetsTheNewestFrameAndTheRestCountAsDropped) {
  auto d = open_dataset(test_source(40, 100));  // a frame every 10 ms
  std::vector<size_t> indices;
  while (auto f = d->next()) {
    indices.push_back(f->index);
    std::this_thread::sleep_for(std::chrono::milliseconds(60));  // six frame periods
  }
  ASSERT_GE(indices.size(), 2u);
  EXPECT_LT(indices.size(), 20u);
  EXPECT_GT(d->frames_dropped(), 20u);
  EXPECT_EQ(indices.size() + d->frames_dropped(), 40u);
  bool gap = false;
  for (size_t i = 1; i < indices.size(); ++i) gap = gap || indices[i] > indices[i - 1] + 1;
  EXPECT_TRUE(gap);
}

TEST(LiveSource, AStopRequestEndsAnEndlessSource) {
  auto d = open_dataset("gst:videotestsrc is-live=true ! video/x-raw,width=64,height=48,framerate=30/1 ! "
                        "videoconvert ! appsink");
  for (int i = 0; i < 3; ++i) ASSERT_TRUE(d->next().has_value());
  request_interrupt();
  EXPECT_FALSE(d->next().has_value());
  clear_interrupt();
}

TEST(LiveSource, BadSourcesAreClearErrors) {
  auto message = [](const std::string& spec) { return test::error_message([&] { open_dataset(spec); }); };
  EXPECT_NE(message("camera:97").find("cannot open camera 97 (V4L2)"), std::string::npos) << message("camera:97");
  EXPECT_NE(message("camera:").find("needs a device"), std::string::npos);
  const std::string no_element = message("gst:nosuchelement ! appsink");
  EXPECT_NE(no_element.find("cannot open the GStreamer pipeline \"nosuchelement ! appsink\""), std::string::npos)
      << no_element;
  EXPECT_NE(message("gst:videotestsrc ! fakesink").find("must end in appsink"), std::string::npos);
  const std::string format = message("gst:videotestsrc num-buffers=5 ! video/x-raw,format=Y444_16LE ! appsink");
  EXPECT_NE(format.find("a pixel format OpenCV cannot read"), std::string::npos) << format;
}
