// Covisibility graph, spanning tree and map point bookkeeping on hand-built keyframes.
#include <gtest/gtest.h>

#include <random>

#include "feature/frame_features.h"
#include "map/map.h"
#include "slam/reference_pose.h"

using namespace darkslam;
using namespace darkslam::map;

namespace {

std::shared_ptr<const feature::FrameFeatures> random_features(size_t n, uint32_t seed) {
  std::mt19937 rng(seed);
  std::vector<cv::KeyPoint> kps;
  cv::Mat desc(static_cast<int>(n), 32, CV_8U);
  for (size_t i = 0; i < n; ++i) {
    kps.emplace_back(cv::Point2f(static_cast<float>(rng() % 640), static_cast<float>(rng() % 480)), 31.f, 0.f, 1.f, 0);
    for (int b = 0; b < 32; ++b) desc.at<uint8_t>(static_cast<int>(i), b) = static_cast<uint8_t>(rng());
  }
  feature::ImageBounds bounds{0, 640, 0, 480};
  return std::make_shared<feature::FrameFeatures>(
      feature::FrameFeatures::build_undistorted(kps, desc, feature::ScaleLevels(8, 1.2), bounds));
}

}  // namespace

TEST(Map, CovisibilityWeightsAndSpanningTree) {
  Map m(0);
  std::vector<KeyFramePtr> kfs;
  for (int k = 0; k < 3; ++k) {
    kfs.push_back(std::make_shared<KeyFrame>(m.next_keyframe_id(), static_cast<size_t>(k), k, random_features(100, k + 1),
                                             SE3(Quat::Identity(), Vec3(-0.1 * k, 0, 0))));
    m.add_keyframe(kfs.back());
  }
  // 40 points seen by kf0 and kf1, 20 of them also by kf2, 10 only by kf1 and kf2.
  auto link = [&](const MapPointPtr& p, int k, size_t idx) {
    p->add_observation(kfs[k].get(), idx);
    kfs[k]->set_point(idx, p);
  };
  for (size_t j = 0; j < 50; ++j) {
    auto p = std::make_shared<MapPoint>(m.next_point_id(), Vec3(0.01 * j, 0, 2), 0);
    if (j < 40) link(p, 0, j);
    link(p, 1, j);
    if (j >= 20) link(p, 2, j);
    m.add_point(p);
  }
  for (auto& kf : kfs) kf->update_connections(15);  // ORB-SLAM's theta_min
  EXPECT_EQ(kfs[0]->weight(kfs[1].get()), 40);
  EXPECT_EQ(kfs[1]->weight(kfs[2].get()), 30);
  EXPECT_EQ(kfs[0]->weight(kfs[2].get()), 20);
  EXPECT_EQ(kfs[1]->best_covisibles(1).front(), kfs[0].get());
  EXPECT_EQ(kfs[1]->parent(), kfs[0].get());
  EXPECT_EQ(kfs[2]->parent(), kfs[1].get());  // its best earlier keyframe

  // Removing kf1 keeps the tree connected and the points consistent.
  kfs[1]->set_bad();
  m.erase_keyframe(kfs[1].get());
  EXPECT_TRUE(kfs[1]->bad());
  EXPECT_EQ(kfs[2]->parent(), kfs[0].get());
  EXPECT_EQ(kfs[0]->weight(kfs[1].get()), 0);
  for (const auto& [id, p] : m.points()) EXPECT_FALSE(p->is_in(kfs[1].get()));
  EXPECT_EQ(m.n_keyframes(), 2u);
  // The first keyframe of a map is never removed.
  kfs[0]->set_bad();
  EXPECT_FALSE(kfs[0]->bad());
}

// A later map's root has an id above 0 (ids run on across the maps of a run). Once map merging
// hung the earlier map's tree under it, its best covisible can be an earlier keyframe of smaller
// id: taking it as parent would close a cycle through the earlier root, and culling it would
// free a keyframe that is still linked.
TEST(Map, ALaterMapsRootStaysTheRootAndIsNeverCulled) {
  Map m(1);
  auto kf = [&](int k) {
    auto f = std::make_shared<KeyFrame>(m.next_keyframe_id(), static_cast<size_t>(k), k, random_features(100, k + 21),
                                        SE3(Quat::Identity(), Vec3(-0.1 * k, 0, 0)));
    m.add_keyframe(f);
    return f;
  };
  const KeyFramePtr old0 = kf(0), old1 = kf(1), root = kf(2), next = kf(3);
  old0->make_root();
  root->make_root();
  auto see = [&](size_t j, std::initializer_list<KeyFrame*> by) {
    auto p = std::make_shared<MapPoint>(m.next_point_id(), Vec3(0.01 * static_cast<double>(j), 0, 2), 0);
    for (KeyFrame* k : by) {
      p->add_observation(k, j);
      k->set_point(j, p);
    }
    m.add_point(p);
  };
  for (size_t j = 0; j < 20; ++j) see(j, {old0.get(), old1.get()});
  for (size_t j = 20; j < 40; ++j) see(j, {root.get(), next.get()});
  old1->update_connections(15);
  next->update_connections(15);
  ASSERT_EQ(old1->parent(), old0.get());
  ASSERT_EQ(next->parent(), root.get());
  old0->set_parent(root.get());  // as map merging joins the two trees
  EXPECT_FALSE(old0->is_root());
  for (size_t j = 40; j < 80; ++j) see(j, {root.get(), old1.get()});  // the seam: more than with `next`
  root->update_connections(15);
  ASSERT_EQ(root->best_covisibles(1).front(), old1.get());
  EXPECT_TRUE(root->is_root());
  EXPECT_EQ(root->parent(), nullptr) << "no parent of its own: old1's chain leads back to it";
  root->set_bad();
  EXPECT_FALSE(root->bad());
  EXPECT_THROW(m.erase_keyframe(root.get()), std::logic_error);
  EXPECT_EQ(m.n_keyframes(), 4u);
}

TEST(Map, ACulledKeyframeIsFreedAndItsPoseToItsParentKeptInTheMapsTable) {
  Map m(0);
  std::vector<KeyFramePtr> kfs;
  for (int k = 0; k < 3; ++k) {
    kfs.push_back(std::make_shared<KeyFrame>(m.next_keyframe_id(), static_cast<size_t>(k), k, random_features(200, k + 7),
                                             SE3(Quat(Eigen::AngleAxisd(0.1 * k, Vec3::UnitY())), Vec3(-0.1 * k, 0, 0))));
    kfs.back()->set_bow(place::BowVector::from_contributions({{3, 0.5}}), {{3, {0, 1}}});
    m.add_keyframe(kfs.back());
  }
  for (size_t j = 0; j < 60; ++j) {
    auto p = std::make_shared<MapPoint>(m.next_point_id(), Vec3(0.01 * j, 0, 2), 0);
    for (int k = 0; k < 3; ++k) {
      p->add_observation(kfs[k].get(), j);
      kfs[k]->set_point(j, p);
    }
    m.add_point(p);
  }
  // A point the map dropped that only kf1's slot still holds.
  auto only_kf1 = std::make_shared<MapPoint>(m.next_point_id(), Vec3(0, 0, 3), 1);
  kfs[1]->set_point(100, only_kf1);
  const std::weak_ptr<MapPoint> weak_point = only_kf1;
  only_kf1.reset();
  for (auto& kf : kfs) kf->update_connections(15);  // ORB-SLAM's theta_min
  const std::weak_ptr<const feature::FrameFeatures> weak_features = kfs[1]->features_ptr();
  const SE3 T_c1_w = kfs[1]->T_c_w();
  ASSERT_EQ(kfs[1]->parent(), kfs[0].get());

  kfs[1]->set_bad();
  m.erase_keyframe(kfs[1].get());
  EXPECT_TRUE(weak_features.expired());
  EXPECT_TRUE(weak_point.expired());
  EXPECT_EQ(kfs[1]->size(), 0u);
  EXPECT_FALSE(kfs[1]->has_bow());
  // A late reader finds an empty feature set with the same pyramid, not freed memory.
  EXPECT_TRUE(kfs[1]->features().empty());
  EXPECT_EQ(kfs[1]->features().levels.n_levels, 8);
  EXPECT_TRUE(kfs[1]->features().features_in_area(320, 240, 100).empty());
  // What the trajectory needs is kept in the map's table: a frame kept relative to kf1 follows
  // kf0 afterwards, also once the keyframe object itself is gone.
  const map::MapLock lock(m);
  EXPECT_EQ(m.n_retired(), 1u);
  const SE3 T_c_c1(Quat(Eigen::AngleAxisd(0.05, Vec3::UnitX())), Vec3(0.02, 0, 0));
  const SE3 before = T_c_c1 * T_c1_w;
  const SE3 after = slam::pose_from_reference(lock, m, *kfs[1], T_c_c1);
  EXPECT_LT((after.translation() - before.translation()).norm(), 1e-12);
  EXPECT_LT(after.quat().angularDistance(before.quat()), 1e-12);
  // The points stay consistent: seen by kf0 and kf2 only.
  for (const auto& [id, p] : m.points()) {
    EXPECT_FALSE(p->is_in(kfs[1].get()));
    EXPECT_EQ(p->n_observations(), 2);
  }
  const uint64_t id1 = kfs[1]->id();
  const std::weak_ptr<KeyFrame> weak_kf1 = kfs[1];
  kfs[1].reset();
  EXPECT_TRUE(weak_kf1.expired()) << "nothing in the map holds a culled keyframe";
  const SE3 move0(Quat(Eigen::AngleAxisd(-0.1, Vec3::UnitZ())), Vec3(0, 0.2, 0));
  kfs[0]->set_pose(kfs[0]->T_c_w() * move0);
  const auto moved = m.pose_from(lock, id1, T_c_c1);
  ASSERT_TRUE(moved.has_value());
  EXPECT_LT(((*moved).translation() - (before * move0).translation()).norm(), 1e-12);
  EXPECT_LT((*moved).quat().angularDistance((before * move0).quat()), 1e-12);
  EXPECT_FALSE(m.pose_from(lock, 99, T_c_c1).has_value()) << "an id the map never held";
}

TEST(MapPoint, RepresentativeDescriptorAndScaleRange) {
  auto f = random_features(4, 9);
  auto features = std::make_shared<feature::FrameFeatures>(*f);
  // Four observations: two identical, one 8 bits away, one unrelated. The representative is
  // the one with the least median distance to the others: the repeated descriptor.
  cv::Mat& d = features->descriptors;
  d.row(0).copyTo(d.row(1));
  d.row(0).copyTo(d.row(2));
  d.at<uint8_t>(2, 0) ^= 0xFF;
  std::vector<KeyFramePtr> kfs;
  auto p = std::make_shared<MapPoint>(0, Vec3(0, 0, 4), 0);
  for (int k = 0; k < 4; ++k) {
    kfs.push_back(std::make_shared<KeyFrame>(k, k, k, features, SE3(Quat::Identity(), Vec3(-0.2 * k, 0, 0))));
    p->add_observation(kfs.back().get(), static_cast<size_t>(k));
  }
  p->update_descriptor();
  EXPECT_EQ(std::memcmp(p->descriptor().data(), d.ptr<uint8_t>(0), 32), 0);
  EXPECT_NE(std::memcmp(p->descriptor().data(), d.ptr<uint8_t>(3), 32), 0);
  p->update_normal_and_depth();
  EXPECT_GT(p->max_distance(), 4.0);
  EXPECT_LT(p->min_distance(), 4.0);
  EXPECT_NEAR(p->normal().z(), 1.0, 0.01);
  EXPECT_EQ(p->predict_level(4.0, std::log(1.2), 8), 0);
  EXPECT_GT(p->predict_level(1.5, std::log(1.2), 8), 3);

  p->set_bad();
  for (auto& kf : kfs) EXPECT_EQ(kf->n_tracked_points(1), 0);
}

// Graph links hold keyframes weakly: a link never keeps a keyframe alive, reads null once the
// keyframe is freed, and throws rather than reading freed memory; links order by id.
TEST(KeyFrameLink, HoldsItsKeyframeWeaklyAndCatchesAFreedOne) {
  auto a = std::make_shared<KeyFrame>(7, 0, 0, random_features(10, 1), SE3());
  auto b = std::make_shared<KeyFrame>(3, 1, 1, random_features(10, 2), SE3());
  const KeyFrameLink la(a.get()), lb(b.get());
  EXPECT_EQ(la.get(), a.get());
  EXPECT_EQ(la->id(), 7u);
  EXPECT_EQ(a.use_count(), 1) << "a link is not an owner";
  KeyFrameLinkSet set{la, lb};
  EXPECT_EQ(set.begin()->id(), 3u) << "ordered by id, not by address";
  EXPECT_EQ(set.count(a.get()), 1u) << "searched with a raw pointer";
  EXPECT_EQ(KeyFrameLink().get(), nullptr);
  a.reset();
  EXPECT_EQ(la.get(), nullptr);
  EXPECT_EQ(la.id(), 7u);
  EXPECT_THROW(la->id(), std::logic_error);
  EXPECT_EQ(set.size(), 2u) << "the set's order stays valid: it keeps the id";
  KeyFrame on_stack(9, 0, 0, random_features(10, 3), SE3());
  EXPECT_THROW(KeyFrameLink{&on_stack}, std::logic_error) << "a keyframe no shared_ptr owns cannot be linked";
}

// A keyframe's neighbours, parent and points link to it weakly: dropping the last owner frees it
// even while its links are in place, and the links then read null.
TEST(KeyFrameLink, TheGraphDoesNotKeepAKeyframeAlive) {
  std::vector<KeyFramePtr> kfs;
  for (int k = 0; k < 2; ++k)
    kfs.push_back(std::make_shared<KeyFrame>(static_cast<uint64_t>(k), static_cast<size_t>(k), k, random_features(40, k + 3), SE3()));
  std::vector<MapPointPtr> points;
  for (size_t j = 0; j < 30; ++j) {
    points.push_back(std::make_shared<MapPoint>(j, Vec3(0.01 * j, 0, 2), 0));
    for (auto& kf : kfs) points.back()->add_observation(kf.get(), j), kf->set_point(j, points.back());
  }
  for (auto& kf : kfs) kf->update_connections(15);  // ORB-SLAM's theta_min
  ASSERT_EQ(kfs[1]->parent(), kfs[0].get());
  ASSERT_EQ(kfs[0]->weight(kfs[1].get()), 30);
  const std::weak_ptr<KeyFrame> weak1 = kfs[1];
  kfs[1].reset();  // without set_bad: the invariant broken on purpose
  EXPECT_TRUE(weak1.expired());
  ASSERT_EQ(kfs[0]->connections().size(), 1u);
  EXPECT_EQ(kfs[0]->connections().begin()->first.get(), nullptr);
  EXPECT_THROW(kfs[0]->best_covisibles(5), std::logic_error) << "a search that meets it stops, clearly";
  EXPECT_EQ(points[0]->observations().rbegin()->first.get(), nullptr);
  EXPECT_THROW(points[0]->observations().rbegin()->first->id(), std::logic_error);
}
