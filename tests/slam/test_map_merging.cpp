// Map merging on two synthetic maps of the same points, the second in another world frame and
// scale (issue 19: the Sim(3) between them is recovered within 1%).
#include <gtest/gtest.h>

#include <algorithm>

#include <random>
#include <set>

#include "feature/frame_features.h"
#include "geometry/camera.h"
#include "geometry/sim3_solver.h"
#include "map/map.h"
#include "slam/map_merging.h"

using namespace darkslam;
using namespace darkslam::map;

namespace {

geometry::PinholeCamera test_camera() {
  io::CameraParams c;
  c.fx = c.fy = 500;
  c.cx = 320;
  c.cy = 240;
  c.width = 640;
  c.height = 480;
  return geometry::PinholeCamera(c);
}

struct World {
  std::vector<Vec3> points;           // in world A
  std::vector<cv::Mat> descriptors;   // one 32-byte row per point
};

World make_world(uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1, 1);
  World w;
  for (int i = 0; i < 400; ++i) {
    w.points.emplace_back(3 * u(rng), 1.5 * u(rng), 5 + 1.5 * u(rng));
    cv::Mat d(1, 32, CV_8U);
    for (int b = 0; b < 32; ++b) d.at<uint8_t>(0, b) = static_cast<uint8_t>(rng());
    w.descriptors.push_back(d);
  }
  return w;
}

// One map: keyframes at poses T_c_A (given in world A), everything expressed in the map's own
// world, p_map = S_map_A * p_A. Keypoint k of a keyframe observes the point index_of[k].
struct SyntheticMap {
  std::shared_ptr<Map> map;
  std::vector<KeyFramePtr> kfs;
  std::vector<MapPointPtr> point_of;  // per world point (nullptr: not in this map)
};

SyntheticMap make_map(int id, const World& w, const std::vector<SE3>& T_c_A, const Sim3& S_map_A, uint32_t seed,
                      std::shared_ptr<Map::IdCounters> ids) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> px_noise(0, 0.5), pos_noise(0, 0.005);
  const auto cam = test_camera();
  SyntheticMap m;
  m.map = std::make_shared<Map>(id, 0, std::move(ids));
  m.point_of.assign(w.points.size(), nullptr);
  const Sim3 S_A_map = S_map_A.inverse();
  for (size_t k = 0; k < T_c_A.size(); ++k) {
    std::vector<cv::KeyPoint> kps;
    cv::Mat desc;
    std::vector<size_t> index_of;
    for (size_t i = 0; i < w.points.size(); ++i) {
      const Vec3 p_c = T_c_A[k] * w.points[i];
      if (p_c.z() <= 0.1) continue;
      const Vec2 px = cam.project_undistorted(p_c) + Vec2(px_noise(rng), px_noise(rng));
      if (px.x() < 0 || px.x() >= 640 || px.y() < 0 || px.y() >= 480) continue;
      kps.emplace_back(cv::Point2f(static_cast<float>(px.x()), static_cast<float>(px.y())), 31.f, 0.f, 1.f, 0);
      desc.push_back(w.descriptors[i]);
      index_of.push_back(i);
    }
    auto f = std::make_shared<feature::FrameFeatures>(feature::FrameFeatures::build_undistorted(
        kps, desc, feature::ScaleLevels(8, 1.2), feature::ImageBounds{0, 640, 0, 480}));
    const SE3 T_c_map = (Sim3(T_c_A[k]) * S_A_map).to_se3();
    auto kf = std::make_shared<KeyFrame>(m.map->next_keyframe_id(), k, static_cast<int64_t>(k), f, T_c_map);
    for (size_t j = 0; j < index_of.size(); ++j) {
      const size_t i = index_of[j];
      if (!m.point_of[i]) {
        const Vec3 p = S_map_A * w.points[i] + S_map_A.scale() * Vec3(pos_noise(rng), pos_noise(rng), pos_noise(rng));
        m.point_of[i] = std::make_shared<MapPoint>(m.map->next_point_id(), p, kf->id());
        m.map->add_point(m.point_of[i]);
      }
      m.point_of[i]->add_observation(kf.get(), j);
      kf->set_point(j, m.point_of[i]);
    }
    if (k == 0) kf->make_root();  // as the initialization makes a map's first keyframe
    m.map->add_keyframe(kf);
    m.kfs.push_back(kf);
  }
  for (auto& kf : m.kfs) kf->update_connections(15);  // ORB-SLAM's theta_min
  for (auto& p : m.point_of) {
    if (!p) continue;
    p->update_descriptor();
    p->update_normal_and_depth();
  }
  return m;
}

double rotation_deg(const Quat& a, const Quat& b) { return a.angularDistance(b) * 180.0 / M_PI; }

}  // namespace

TEST(MapMerging, RecoversAKnownSim3AndMovesTheMap) {
  const World w = make_world(3);
  // Map A's keyframes on the left, map B's on the right; the middle ones see the same points.
  std::vector<SE3> left, right;
  for (int k = 0; k < 4; ++k) left.emplace_back(Quat::Identity(), Vec3(0.8 - 0.25 * k, 0, 0));
  for (int k = 0; k < 4; ++k) right.emplace_back(Quat(Eigen::AngleAxisd(0.05 * k, Vec3::UnitY())), Vec3(-0.2 - 0.25 * k, 0.05, 0));
  const Sim3 S_B_A(Eigen::AngleAxisd(0.7, Vec3(0.2, 1, 0.3).normalized()).toRotationMatrix(), Vec3(2.0, -1.0, 0.5), 0.37);
  auto ids = std::make_shared<Map::IdCounters>();
  SyntheticMap a = make_map(0, w, left, Sim3(), 5, ids);
  SyntheticMap b = make_map(1, w, right, S_B_A, 6, ids);

  // The Sim(3) from B's first keyframe's points to A's last keyframe's (the overlap).
  const KeyFramePtr& kb = b.kfs.front();
  const KeyFramePtr& ka = a.kfs.back();
  std::vector<geometry::Sim3Correspondence> corr;
  std::vector<MapPointPtr> matched(kb->size());
  for (size_t i = 0; i < w.points.size(); ++i) {
    const auto& pb = b.point_of[i];
    const auto& pa = a.point_of[i];
    if (!pb || !pa || !pb->is_in(kb.get()) || !pa->is_in(ka.get())) continue;
    const size_t ib = pb->index_in(kb.get()), ia = pa->index_in(ka.get());
    corr.push_back({kb->T_c_w() * pb->position(), ka->T_c_w() * pa->position(), kb->features().undistorted_px[ib],
                    ka->features().undistorted_px[ia]});
    matched[ib] = pa;
  }
  ASSERT_GE(corr.size(), 50u);
  const auto ransac = geometry::ransac_sim3(corr, test_camera().K());
  ASSERT_TRUE(ransac.ok);
  slam::LoopMatch match;
  match.keyframe = kb;
  match.loop_keyframe = ka;
  match.S_c_w = ransac.S_1_2 * Sim3(ka->T_c_w());  // kb's pose in A's world
  match.matched = matched;
  for (const auto& p : a.point_of)
    if (p) match.loop_points.push_back(p);
  match.sim3_inliers = ransac.n_inliers;
  match.matches = static_cast<int>(corr.size());

  // Merge A (the earlier map) into B (the current one): A's world moves by S_B_A.
  const size_t points_before = a.map->n_points() + b.map->n_points();
  slam::EssentialGraphProblem graph;
  const slam::MapMergeEvent ev = [&] {
    const map::TwoMapLock lock(*a.map, *b.map);
    return slam::merge_maps(lock, *a.map, b.map, match, test_camera(), graph, 15);  // ORB-SLAM's theta_min
  }();
  EXPECT_EQ(graph.stats.nodes, 8u) << "the graph spans both parts";
  slam::essential_graph_solve(graph);
  {
    const map::MapLock lock(*b.map);
    slam::essential_graph_merge(lock, *b.map, graph);
  }
  EXPECT_EQ(graph.stats.keyframes_propagated, 0u);
  EXPECT_NEAR(ev.scale / S_B_A.scale(), 1.0, 0.01);
  EXPECT_EQ(ev.moved.keyframes, 4u);
  EXPECT_EQ(a.map->n_keyframes(), 0u);
  EXPECT_EQ(a.map->n_points(), 0u);
  EXPECT_EQ(a.map->merged_into(), b.map);
  EXPECT_NEAR(a.map->merged_scale(), ev.scale, 1e-12);
  EXPECT_EQ(b.map->n_keyframes(), 8u);
  EXPECT_LT(b.map->n_points(), points_before) << "the seam's duplicated points are fused";

  // Every moved keyframe and point is where S_B_A puts it, within 1% of the scene's size in B.
  const double scene = S_B_A.scale() * 5.0;
  for (size_t k = 0; k < 4; ++k) {
    const SE3 T_true = (Sim3(left[k]) * S_B_A.inverse()).to_se3();
    EXPECT_LT((a.kfs[k]->centre_w() - T_true.inverse().translation()).norm(), 0.01 * scene) << "keyframe " << k;
    EXPECT_LT(rotation_deg(a.kfs[k]->T_c_w().quat(), T_true.quat()), 0.5) << "keyframe " << k;
  }
  for (size_t i = 0; i < w.points.size(); ++i) {
    const auto& p = a.point_of[i];
    if (!p || p->bad()) continue;
    EXPECT_LT((p->position() - S_B_A * w.points[i]).norm(), 0.01 * scene) << "point " << i;
  }
  // One spanning tree: A's root hangs under B's.
  EXPECT_EQ(a.kfs.front()->parent(), b.kfs.front().get());
  EXPECT_FALSE(a.kfs.front()->is_root());
  // ... and stays one tree when the graph is updated after the merge, as local mapping does:
  // B's root, whose best covisibles now include A's keyframes of smaller ids, takes no parent
  // (it would close a cycle through A's old root), and it is never culled, whatever its id.
  KeyFrame* root = b.kfs.front().get();
  const map::MapLock lock(*b.map);
  const auto parentless = [&] {
    std::set<uint64_t> ids;
    for (const auto& [id, kf] : b.map->keyframes())
      if (!kf->parent()) ids.insert(id);
    return ids;
  };
  const std::set<uint64_t> parentless_before = parentless();
  for (const auto& [id, kf] : b.map->keyframes()) kf->update_connections(15);
  ASSERT_NE(root->id(), 0u);
  ASSERT_TRUE(std::any_of(root->connections().begin(), root->connections().end(),
                          [&](const auto& c) { return c.first.id() < root->id(); }))
      << "the test needs B's root covisible with a keyframe of smaller id";
  EXPECT_TRUE(root->is_root());
  EXPECT_EQ(root->parent(), nullptr);
  EXPECT_EQ(parentless(), parentless_before);
  for (const auto& [id, kf] : b.map->keyframes()) {
    const KeyFrame* k = kf.get();
    for (size_t steps = 0; k->parent() && steps <= b.map->n_keyframes(); ++steps) k = k->parent();
    EXPECT_EQ(k->parent(), nullptr) << "keyframe " << id << ": its parents form a cycle";
  }
  root->set_bad();
  EXPECT_FALSE(root->bad());
  EXPECT_THROW(b.map->erase_keyframe(root), std::logic_error) << "a root would be freed while still linked";
  EXPECT_EQ(b.map->n_keyframes(), 8u);
  // Ids stay unique across the maps.
  std::set<uint64_t> kf_ids;
  for (const auto& [id, kf] : b.map->keyframes()) kf_ids.insert(kf->id());
  EXPECT_EQ(kf_ids.size(), 8u);
}
