// Writes a derived dataset (enhanced, simulated) in the layout it was read from: every image at
// the same relative path, and the layout's other files (timestamps, ground truth, calibration)
// copied unchanged, so the result opens with the same reader. A video is written as a TUM
// layout (lossless PNG frames under rgb/ and rgb.txt with the frame timestamps).
//
// Images are written atomically one by one; the timestamp list (rgb.txt, data.csv, times.txt)
// is written last by finish(), so an interrupted run never looks like a complete dataset.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include <opencv2/core/mat.hpp>

#include "io/dataset.h"

namespace darkslam::io {

class DatasetWriter {
 public:
  // Error if out_dir is the source's own root (that would overwrite the input).
  DatasetWriter(const Dataset& source, const std::filesystem::path& out_dir);

  // `frame` is the source frame that `image` was derived from.
  void write(const Frame& frame, const cv::Mat& image);
  // Copies the layout's files; must be called once after the last write().
  void finish();

  const std::filesystem::path& out_dir() const { return out_dir_; }
  // Layout of what is written (the source's, or TUM for a video).
  DatasetKind output_kind() const { return output_kind_; }

 private:
  const Dataset& source_;
  std::filesystem::path out_dir_;
  DatasetKind output_kind_;
  std::vector<std::pair<int64_t, std::string>> written_;  // video: timestamp, relative path
};

}  // namespace darkslam::io
