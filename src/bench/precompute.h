// Enhancement done once per sequence for the slow enhancers.
//
// Zero-DCE takes ~0.2 s per 640x480 frame on the 2-core machine (an EnlightenGAN ONNX export
// more), so in the paper suite, where every (sequence, enhancer) is run 5 times and matched
// once, enhancing every frame again in each child is most of the suite's time. For an enhancer
// slower than a threshold the bench first writes the enhanced sequence once (`darkslam enhance
// --gray --json`, in the pool, before the runs); its runs and its matching experiment then read
// those frames with enhancer none. They are the 8-bit gray images the run would have computed
// (lossless PNG), so a run sees the same input; its enhance time per frame is the
// precomputation's median, added to its total. The one difference: the SLAM threads get the
// frames at the pace of a fast enhancer (a threaded run depends on that pace).
//
// Folder: OUT/enhanced/SEQ/ENH/ with frames/ (the dataset), enhance.json, enhance.log and
// result.json (written last, for the same command: complete, skipped next time). The jobs are
// planned in bench/plan.h.
#pragma once

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <opencv2/core/mat.hpp>

#include "bench/data.h"
#include "enhance/enhancer.h"

namespace darkslam::bench {

struct Precomputed {
  std::string dataset;          // the enhanced copy (a dataset spec for darkslam run/matches)
  double enhance_ms = 0.0;      // median per frame when it was enhanced
};

// Per enhancer: its time on `frame` (the second of two calls), ms.
std::vector<double> time_enhancers(const std::vector<std::unique_ptr<enhance::Enhancer>>& enhancers,
                                   const cv::Mat& frame);

}  // namespace darkslam::bench
