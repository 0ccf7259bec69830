// Map merging, as ORB-SLAM3's atlas does it (Campos et al., "ORB-SLAM3", IEEE T-RO 2021,
// Sec. VII-A "Map merging"): when place recognition finds the current keyframe in an earlier map
// (bag-of-words candidates from that map's database, then the loop detector's Sim(3)
// verification), the earlier map moves into the current one by the Sim(3) between them, the
// seam's duplicated points are fused, the covisibility and the spanning tree are linked, and one
// essential-graph optimization runs. The current map absorbs the earlier one, so tracking keeps
// its map, its frame and its scale; frames tracked in the earlier map follow their keyframes.
#pragma once

#include <cstdint>
#include <memory>

#include "common/sim3.h"
#include "geometry/camera.h"
#include "map/map.h"
#include "slam/essential_graph.h"
#include "slam/loop_detector.h"

namespace darkslam::slam {

struct MapMoveCounts {
  size_t keyframes = 0;
  size_t points = 0;
};

// Moves every keyframe and point of `from` into `into`'s world: p_into = S_into_from * p_from,
// keyframe poses follow (KeyFrame::move_to_world); keyframes enter into's database; from's
// spanning tree hangs under into's root. `from` is left empty and marked merged into `into`.
// Ids are unique across the maps of a run (map::Map::IdCounters). `lock` holds both maps.
MapMoveCounts move_map(const map::TwoMapLock& lock, map::Map& from, const std::shared_ptr<map::Map>& into, const Sim3& S_into_from);

struct MapMergeEvent {
  int from_map = -1, into_map = -1;
  uint64_t keyframe_id = 0, match_keyframe_id = 0;
  size_t frame_index = 0, match_frame_index = 0;
  int sim3_inliers = 0, matches = 0;
  double scale = 1.0;  // of S_into_from
  MapMoveCounts moved;
  int fused = 0;
};

// ORB-SLAM3's check of a merge candidate in the current map's covisible keyframes (instead of
// waiting for the next keyframes): each of `match.keyframe`'s best covisible keyframes, placed in
// the earlier map's world by the match's Sim(3), must find at least min_matches of the earlier
// map's points (match.loop_points) by projection. Returns how many do, of up to `n` checked.
// `lock` holds both maps.
int confirm_in_covisible(const map::TwoMapLock& lock, const LoopMatch& match, const geometry::PinholeCamera& camera, size_t n, int min_matches);

// The merge for a verified match of into's keyframe `match.keyframe` with from's
// `match.loop_keyframe` (match.S_c_w: the keyframe's pose in from's world): move_map, fusion
// of the matched and projected points, links, and the snapshot of the essential graph over
// both parts (`graph`), which the caller solves without the lock and merges into `into`
// (essential_graph.h). `lock` holds both maps; the caller has paused local mapping and keeps
// it paused until the graph is merged. min_covisibility_weight: the covisibility graph's
// (SlamOptions::min_covisibility_weight).
MapMergeEvent merge_maps(const map::TwoMapLock& lock, map::Map& from, const std::shared_ptr<map::Map>& into, const LoopMatch& match,
                         const geometry::PinholeCamera& camera, EssentialGraphProblem& graph,
                         int min_covisibility_weight);

}  // namespace darkslam::slam
