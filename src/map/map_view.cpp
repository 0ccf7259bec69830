#include "map/map_view.h"

#include <algorithm>

namespace darkslam::map {
namespace {

MapView::Edge edge(uint64_t a, uint64_t b) { return a < b ? MapView::Edge{a, b} : MapView::Edge{b, a}; }

// Keeps each undirected edge once (both keyframes list it).
void sort_unique(std::vector<MapView::Edge>& edges) {
  std::sort(edges.begin(), edges.end());
  edges.erase(std::unique(edges.begin(), edges.end()), edges.end());
}

}  // namespace

MapView view_of(const Map& map, int min_covisibility_weight) {
  MapView v;
  v.map_id = map.id();
  {
    const MapLock lock(map);
    v.points.reserve(map.n_points());
    for (const auto& [id, p] : map.points()) {
      if (!p->bad()) v.points.push_back({id, p->position(), p->n_observations()});
    }
    v.keyframes.reserve(map.n_keyframes());
    for (const auto& [id, kf] : map.keyframes()) {
      if (kf->bad()) continue;
      v.keyframes.push_back({id, kf->frame_index(), kf->t_ns(), kf->T_w_c()});
      for (const auto& [other, weight] : kf->connections()) {
        if (weight >= min_covisibility_weight && !other->bad()) v.covisibility.push_back(edge(id, other->id()));
      }
      if (const KeyFrame* parent = kf->parent(); parent && !parent->bad()) v.spanning.push_back(edge(id, parent->id()));
      for (const KeyFrame* other : kf->loop_edges()) {
        if (!other->bad()) v.loops.push_back(edge(id, other->id()));
      }
    }
  }
  std::sort(v.points.begin(), v.points.end(), [](const auto& a, const auto& b) { return a.id < b.id; });
  sort_unique(v.covisibility);
  sort_unique(v.spanning);
  sort_unique(v.loops);
  return v;
}

}  // namespace darkslam::map
