#include "view/state_json.h"

#include <cmath>
#include <unordered_map>

namespace darkslam::view {
namespace {

// Five decimals (10 um for a map in metres, 1e-5 of the median depth of a monocular map's first
// frames): the page needs no more, and the JSON is a third as long as with every digit.
double rounded(double v) { return std::round(v * 1e5) / 1e5; }

void append(std::vector<double>& out, const Vec3& p) {
  out.push_back(rounded(p.x()));
  out.push_back(rounded(p.y()));
  out.push_back(rounded(p.z()));
}

void append_pose(std::vector<double>& out, const SE3& T) {
  append(out, T.translation());
  const Quat& q = T.quat();
  for (double v : {q.x(), q.y(), q.z(), q.w()}) out.push_back(rounded(v));
}

std::vector<double> segments(const std::vector<map::MapView::Edge>& edges,
                            const std::unordered_map<uint64_t, Vec3>& centre_w) {
  std::vector<double> out;
  out.reserve(edges.size() * 6);
  for (const auto& [a, b] : edges) {
    const auto ia = centre_w.find(a), ib = centre_w.find(b);
    if (ia == centre_w.end() || ib == centre_w.end()) continue;
    append(out, ia->second);
    append(out, ib->second);
  }
  return out;
}

}  // namespace

nlohmann::json points_json(const map::MapView& map) {
  std::vector<double> xyz;
  std::vector<int> obs;
  xyz.reserve(map.points.size() * 3);
  obs.reserve(map.points.size());
  for (const auto& p : map.points) {
    append(xyz, p.p_w);
    obs.push_back(p.observations);
  }
  return {{"xyz", std::move(xyz)}, {"obs", std::move(obs)}};
}

nlohmann::json keyframes_json(const std::vector<uint64_t>& ids, const std::vector<SE3>& T_w_c) {
  std::vector<double> pose;
  pose.reserve(T_w_c.size() * 7);
  for (const SE3& T : T_w_c) append_pose(pose, T);
  return {{"id", ids}, {"pose", std::move(pose)}};
}

nlohmann::json keyframes_json(const map::MapView& map) {
  std::vector<uint64_t> ids;
  std::vector<SE3> poses;
  for (const auto& kf : map.keyframes) {
    ids.push_back(kf.id);
    poses.push_back(kf.T_w_c);
  }
  return keyframes_json(ids, poses);
}

nlohmann::json edges_json(const map::MapView& map) {
  std::unordered_map<uint64_t, Vec3> centre_w;
  for (const auto& kf : map.keyframes) centre_w[kf.id] = kf.T_w_c.translation();
  return {{"covisibility", segments(map.covisibility, centre_w)},
          {"spanning", segments(map.spanning, centre_w)},
          {"loop", segments(map.loops, centre_w)}};
}

nlohmann::json xyz_json(const std::vector<Vec3>& p_w) {
  std::vector<double> xyz;
  xyz.reserve(p_w.size() * 3);
  for (const auto& p : p_w) append(xyz, p);
  return xyz;
}

nlohmann::json pose_json(const SE3& T_w_c) {
  std::vector<double> out;
  append_pose(out, T_w_c);
  return out;
}

}  // namespace darkslam::view
