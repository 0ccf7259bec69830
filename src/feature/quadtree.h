// Quadtree distribution of corners (ORB-SLAM2's "DistributeOctTree", written anew).
//
// The area is cut into round(width / height) square-ish root nodes; then, breadth-first, every
// node holding more than one corner is split into four, dropping empty children, until the
// node count reaches the target. In the round that would overshoot, the most populated nodes
// are split first. Each final node keeps its strongest corner, so the result is spread over the
// image instead of clustering on the most textured region.
#pragma once

#include <vector>

#include <opencv2/core/types.hpp>

namespace darkslam::feature {

// Reusable workspace (allocations survive between calls).
class QuadtreeDistributor {
 public:
  // Indices into `corners` (increasing) of at most `target` selected corners: the tree is split
  // until it has `nodes` nodes (default: target), each node offers its strongest corner, and
  // the `target` strongest offers are kept. nodes = target is ORB-SLAM2's distribution; larger
  // values trade spatial spread for corner strength (nodes >= corners keeps the strongest
  // corners regardless of position). Corners outside `area` are clamped into it.
  void distribute(const std::vector<cv::KeyPoint>& corners, const cv::Rect2f& area, int target,
                  std::vector<int>& selected, int nodes = 0);

 private:
  struct Node {
    float x0, y0, x1, y1;
    int begin, end;  // range in order_
    int count() const { return end - begin; }
  };
  void split(const Node& node, const std::vector<cv::KeyPoint>& corners, std::vector<Node>& out);

  std::vector<int> order_;
  std::vector<Node> nodes_, next_;
};

}  // namespace darkslam::feature
