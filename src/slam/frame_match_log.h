// The tracked frames' matches, kept for the final refinement of their poses (SlamOptions::
// refine_frame_poses), in an unlinked temporary file instead of memory: a run's memory does not
// grow with its length by them (200 matches of 16 bytes per frame: 3 KB, over 300 MB per hour at
// 30 Hz). Only the tracking thread appends; reads come after the run (System::finish).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace darkslam::slam {

// A keypoint of a tracked frame and the map point it matched (an inlier of the final pose
// optimization).
struct FrameMatch {
  uint32_t point_id;
  float u, v;  // undistorted keypoint position, px
  uint8_t level;
};

class FrameMatchLog {
 public:
  // Where a frame's matches are in the log.
  struct Span {
    uint64_t offset = 0;  // in matches
    uint32_t count = 0;
  };

  // dir: where the file is made ("" : $TMPDIR, else /tmp); opened at the first append.
  explicit FrameMatchLog(std::string dir = "");
  ~FrameMatchLog();
  FrameMatchLog(const FrameMatchLog&) = delete;
  FrameMatchLog& operator=(const FrameMatchLog&) = delete;

  Span append(const std::vector<FrameMatch>& matches);
  std::vector<FrameMatch> read(const Span& span) const;
  uint64_t size() const { return n_; }  // matches written

 private:
  void open();

  std::string dir_;
  int fd_ = -1;
  uint64_t n_ = 0;
};

}  // namespace darkslam::slam
