// The tracked frames' matches on disk: what is appended is read back, and a folder that cannot
// take the file is a clear error.
#include <gtest/gtest.h>

#include <cstdlib>

#include "common/error.h"
#include "slam/frame_match_log.h"

using namespace darkslam;
using namespace darkslam::slam;

namespace {

std::vector<FrameMatch> matches(uint32_t first_id, size_t n) {
  std::vector<FrameMatch> m;
  for (size_t k = 0; k < n; ++k)
    m.push_back({first_id + static_cast<uint32_t>(k), 0.25f * k, 480.f - k, static_cast<uint8_t>(k % 8)});
  return m;
}

void expect_equal(const std::vector<FrameMatch>& a, const std::vector<FrameMatch>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (size_t k = 0; k < a.size(); ++k) {
    EXPECT_EQ(a[k].point_id, b[k].point_id);
    EXPECT_EQ(a[k].u, b[k].u);
    EXPECT_EQ(a[k].v, b[k].v);
    EXPECT_EQ(a[k].level, b[k].level);
  }
}

}  // namespace

TEST(FrameMatchLog, WhatIsAppendedIsReadBackInAnyOrder) {
  FrameMatchLog log;
  std::vector<std::vector<FrameMatch>> frames;
  std::vector<FrameMatchLog::Span> spans;
  for (uint32_t f = 0; f < 50; ++f) {
    frames.push_back(matches(1000 * f, f % 7 == 3 ? 0 : 20 + 3 * f));  // some frames without matches
    spans.push_back(log.append(frames.back()));
  }
  size_t total = 0;
  for (const auto& f : frames) total += f.size();
  EXPECT_EQ(log.size(), total);
  for (size_t f = frames.size(); f-- > 0;) expect_equal(log.read(spans[f]), frames[f]);
  expect_equal(log.read(spans[10]), frames[10]);
  EXPECT_TRUE(log.read(spans[3]).empty());
}

TEST(FrameMatchLog, AFolderThatCannotTakeTheFileIsAClearError) {
  FrameMatchLog log("/nonexistent/darkslam-folder");
  EXPECT_TRUE(log.append({}).count == 0);  // nothing to write: no file yet
  try {
    log.append(matches(0, 5));
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/darkslam-folder"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("TMPDIR"), std::string::npos) << e.what();
  }
}
