// A copy of what a map holds, for readers that draw it (the web viewer, src/view/): point
// positions and observation counts, keyframe poses, and the graph edges as keyframe id pairs.
// Taken under the map's mutex in one short pass; nothing in it refers back to the map.
#pragma once

#include <cstdint>
#include <utility>
#include <vector>

#include "common/types.h"
#include "map/map.h"

namespace darkslam::map {

struct MapView {
  struct Point {
    uint64_t id = 0;
    Vec3 p_w;
    int observations = 0;
  };
  struct Frame {
    uint64_t id = 0;
    size_t frame_index = 0;
    int64_t t_ns = 0;
    SE3 T_w_c;
  };
  using Edge = std::pair<uint64_t, uint64_t>;  // keyframe ids, first < second

  int map_id = -1;
  std::vector<Point> points;        // not bad, in id order
  std::vector<Frame> keyframes;     // not bad, in id order
  std::vector<Edge> covisibility;   // weight >= min_covisibility_weight
  std::vector<Edge> spanning;       // child -> parent of the spanning tree
  std::vector<Edge> loops;          // loop edges of loop closing
};

// Locks the map while copying. Each undirected edge appears once.
MapView view_of(const Map& map, int min_covisibility_weight = 15);

}  // namespace darkslam::map
