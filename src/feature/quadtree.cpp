#include "feature/quadtree.h"

#include <algorithm>
#include <cmath>
#include <numeric>

namespace darkslam::feature {

namespace {
// A node narrower than this is not split further (corners closer than this are duplicates).
constexpr float kMinNodeSide = 1.0f;
}  // namespace

void QuadtreeDistributor::split(const Node& node, const std::vector<cv::KeyPoint>& corners,
                                std::vector<Node>& out) {
  const float xm = 0.5f * (node.x0 + node.x1), ym = 0.5f * (node.y0 + node.y1);
  int* first = order_.data() + node.begin;
  int* last = order_.data() + node.end;
  // Partition the node's range: left | right, then each half: top | bottom.
  int* mid_x = std::partition(first, last, [&](int i) { return corners[i].pt.x < xm; });
  int* mid_left = std::partition(first, mid_x, [&](int i) { return corners[i].pt.y < ym; });
  int* mid_right = std::partition(mid_x, last, [&](int i) { return corners[i].pt.y < ym; });
  const int base = node.begin;
  auto offset = [&](const int* p) { return base + static_cast<int>(p - first); };
  const Node children[4] = {
      {node.x0, node.y0, xm, ym, offset(first), offset(mid_left)},
      {node.x0, ym, xm, node.y1, offset(mid_left), offset(mid_x)},
      {xm, node.y0, node.x1, ym, offset(mid_x), offset(mid_right)},
      {xm, ym, node.x1, node.y1, offset(mid_right), offset(last)},
  };
  for (const Node& c : children) {
    if (c.count() > 0) out.push_back(c);
  }
}

void QuadtreeDistributor::distribute(const std::vector<cv::KeyPoint>& corners, const cv::Rect2f& area,
                                     int keep, std::vector<int>& selected, int nodes) {
  selected.clear();
  if (corners.empty() || keep <= 0) return;
  const int target = std::max(keep, nodes);
  const int n = static_cast<int>(corners.size());
  order_.resize(n);
  std::iota(order_.begin(), order_.end(), 0);

  // Root nodes: columns of roughly square shape over the area.
  const int n_roots = std::max(1, static_cast<int>(std::lround(area.width / std::max(area.height, 1.0f))));
  const float root_w = area.width / static_cast<float>(n_roots);
  auto root_of = [&](int i) {
    const int r = static_cast<int>((corners[i].pt.x - area.x) / root_w);
    return std::clamp(r, 0, n_roots - 1);
  };
  std::sort(order_.begin(), order_.end(), [&](int a, int b) { return root_of(a) < root_of(b); });
  nodes_.clear();
  for (int r = 0, pos = 0; r < n_roots; ++r) {
    const int begin = pos;
    while (pos < n && root_of(order_[pos]) == r) ++pos;
    if (pos > begin) {
      nodes_.push_back({area.x + r * root_w, area.y, area.x + (r + 1) * root_w, area.y + area.height, begin, pos});
    }
  }

  auto splittable = [](const Node& node) {
    return node.count() > 1 && (node.x1 - node.x0) > kMinNodeSide && (node.y1 - node.y0) > kMinNodeSide;
  };
  while (static_cast<int>(nodes_.size()) < target) {
    const int n_split = static_cast<int>(std::count_if(nodes_.begin(), nodes_.end(), splittable));
    if (n_split == 0) break;
    next_.clear();
    if (static_cast<int>(nodes_.size()) + 3 * n_split <= target) {
      // A full breadth-first round cannot overshoot: split every node that can be split.
      for (const Node& node : nodes_) {
        if (splittable(node)) {
          split(node, corners, next_);
        } else {
          next_.push_back(node);
        }
      }
      nodes_.swap(next_);
      continue;
    }
    // Last round: split the most populated nodes first until the target is reached.
    std::stable_sort(nodes_.begin(), nodes_.end(), [](const Node& a, const Node& b) { return a.count() > b.count(); });
    int count = static_cast<int>(nodes_.size());
    size_t i = 0;
    for (; i < nodes_.size() && count < target; ++i) {
      if (!splittable(nodes_[i])) {
        next_.push_back(nodes_[i]);
        continue;
      }
      const size_t before = next_.size();
      split(nodes_[i], corners, next_);
      count += static_cast<int>(next_.size() - before) - 1;
    }
    next_.insert(next_.end(), nodes_.begin() + static_cast<std::ptrdiff_t>(i), nodes_.end());
    nodes_.swap(next_);
  }

  // The strongest corner of every node; ties broken by index so the result is deterministic.
  selected.reserve(nodes_.size());
  for (const Node& node : nodes_) {
    int best = order_[node.begin];
    for (int k = node.begin + 1; k < node.end; ++k) {
      const int i = order_[k];
      if (corners[i].response > corners[best].response || (corners[i].response == corners[best].response && i < best)) {
        best = i;
      }
    }
    selected.push_back(best);
  }
  if (static_cast<int>(selected.size()) > keep) {
    std::nth_element(selected.begin(), selected.begin() + keep, selected.end(), [&](int a, int b) {
      return corners[a].response > corners[b].response || (corners[a].response == corners[b].response && a < b);
    });
    selected.resize(keep);
  }
  std::sort(selected.begin(), selected.end());
}

}  // namespace darkslam::feature
