// The JSON the page draws (data/viewer/viewer.js reads it), built the same way for a live run
// (live_view.h) and a finished one (run_folder.h). Positions are in the world of the run's map
// (the first keyframe's camera frame: x right, y down, z forward), as flat float arrays:
//   points     {xyz: [x,y,z,...], obs: [n,...]}
//   keyframes  {id: [...], pose: [tx,ty,tz,qx,qy,qz,qw,...]}   (T_w_c)
//   edges      {covisibility|spanning|loop: [x1,y1,z1,x2,y2,z2,...]}
//   trajectory {frame: [...], xyz: [...], error_m: [...] (finished runs with ground truth)}
#pragma once

#include <nlohmann/json.hpp>
#include <vector>

#include "common/types.h"
#include "map/map_view.h"

namespace darkslam::view {

nlohmann::json points_json(const map::MapView& map);
nlohmann::json keyframes_json(const std::vector<uint64_t>& ids, const std::vector<SE3>& T_w_c);
nlohmann::json keyframes_json(const map::MapView& map);
nlohmann::json edges_json(const map::MapView& map);
// Positions only.
nlohmann::json xyz_json(const std::vector<Vec3>& p_w);
nlohmann::json pose_json(const SE3& T_w_c);  // [tx,ty,tz,qx,qy,qz,qw]

}  // namespace darkslam::view
