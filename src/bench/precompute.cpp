#include "bench/precompute.h"

#include "common/timer.h"
#include "enhance/enhancer.h"

namespace darkslam::bench {

std::vector<double> time_enhancers(const std::vector<std::unique_ptr<enhance::Enhancer>>& enhancers,
                                   const cv::Mat& frame) {
  std::vector<double> ms;
  enhance::EnhanceOutput out;
  for (const auto& enhancer : enhancers) {
    enhancer->apply(frame, out);  // the first call allocates (and warms the caches)
    Stopwatch clock;
    enhancer->apply(frame, out);
    ms.push_back(clock.elapsed_ms());
  }
  return ms;
}

}  // namespace darkslam::bench
