// A keyframe: an immutable set of features plus a pose and the map points its keypoints observe,
// linked to other keyframes by the covisibility graph (weights = shared points) and a spanning
// tree (Mur-Artal et al. 2015, Sec. III-D).
//
// Locking: pose, point associations and graph links are guarded by the owning Map's mutex.
// The links are KeyFrameLinks (weak; keyframe_link.h); what the accessors return from them are
// raw pointers, valid while the lock is held.
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <set>
#include <vector>

#include "common/types.h"
#include "feature/frame_features.h"
#include "feature/matcher.h"
#include "place/bow.h"
#include "common/sim3.h"
#include "map/map_point.h"

namespace darkslam::map {

class KeyFrame : public std::enable_shared_from_this<KeyFrame> {
 public:
  KeyFrame(uint64_t id, size_t frame_index, int64_t t_ns, std::shared_ptr<const feature::FrameFeatures> features,
           const SE3& T_c_w);

  uint64_t id() const { return id_; }
  size_t frame_index() const { return frame_index_; }
  int64_t t_ns() const { return t_ns_; }
  const feature::FrameFeatures& features() const { return *features_; }
  const std::shared_ptr<const feature::FrameFeatures>& features_ptr() const { return features_; }
  size_t size() const { return points_.size(); }

  const SE3& T_c_w() const { return T_c_w_; }
  SE3 T_w_c() const { return T_c_w_.inverse(); }
  Vec3 centre_w() const { return T_c_w_.inverse().translation(); }
  void set_pose(const SE3& T_c_w) { T_c_w_ = T_c_w; }

  // Map point of keypoint i (nullptr if none).
  const MapPointPtr& point(size_t i) const { return points_[i]; }
  const std::vector<MapPointPtr>& points() const { return points_; }
  void set_point(size_t i, MapPointPtr p) { points_[i] = std::move(p); }
  void erase_point(size_t i) { points_[i].reset(); }
  void erase_point(const MapPoint* p);
  // Points that are not bad and observed by at least `min_observations` keyframes.
  int n_tracked_points(int min_observations) const;

  // Covisibility graph.
  // Recounts shared points and links the keyframes sharing at least min_weight (ORB-SLAM's
  // theta_min, 15: DarkSLAM.mapping.minCovisibilityWeight), or the best one when none does.
  void update_connections(int min_weight);
  void add_connection(KeyFrame* kf, int weight);
  void erase_connection(KeyFrame* kf);
  const KeyFrameLinkMap<int>& connections() const { return connections_; }
  std::vector<KeyFrame*> best_covisibles(size_t n) const;  // by decreasing weight
  std::vector<KeyFrame*> covisibles_with_weight(int min_weight) const;
  int weight(KeyFrame* kf) const;

  // Spanning tree. A map's root is its first keyframe (the initialization's reference; the
  // first keyframe of a loaded map): it has no parent, takes none from its connections and is
  // never culled, whatever its id (ids run on across the maps of a run). set_parent() with a
  // keyframe makes a root an ordinary node (map merging hangs one map's tree under the other's
  // root).
  KeyFrame* parent() const { return parent_.get(); }
  const KeyFrameLinkSet& children() const { return children_; }
  void set_parent(KeyFrame* parent);
  void make_root() { root_ = true; }
  bool is_root() const { return root_; }

  // Loop edges (loop closing): kept in the essential graph for good; such keyframes are never
  // culled.
  void add_loop_edge(KeyFrame* kf) { loop_edges_.insert(kf); }
  const KeyFrameLinkSet& loop_edges() const { return loop_edges_; }

  bool bad() const { return bad_; }
  // Removes the keyframe from the graph (children move to its parent) and from its points, and
  // frees what only a keyframe in the map needs: its features, point slots and bag of words
  // (size() is 0 after it). Map::erase_keyframe then keeps what the trajectory needs of it
  // (its pose relative to its parent, and the parent's id: map::RetiredKeyframe), and the
  // object is freed once no shared_ptr holds it; nothing in the graph points to it any more.
  // The caller holds the map mutex. A map's root is never removed: set_bad() leaves it as it is.
  void set_bad();
  // A removed keyframe's pose relative to its parent when it was removed (ORB-SLAM2's mTcp),
  // for the map's table of culled keyframes.
  const SE3& T_c_parent() const { return T_c_parent_; }
  // Map merging: the pose and the removed keyframe's T_c_parent in another world of `scale`
  // times this one's units (T_c_new = (Sim3(T_c_w) * S_w_new).to_se3()).
  void move_to_world(const Sim3& S_w_new);

  // Bag of words of the descriptors and their feature vector (vocabulary node -> keypoint
  // indices), set once by tracking before the keyframe is handed to mapping; empty without a
  // vocabulary.
  void set_bow(place::BowVector bow, feature::FeatureGroups groups) {
    bow_ = std::move(bow);
    bow_groups_ = std::make_shared<const feature::FeatureGroups>(std::move(groups));
    has_bow_ = true;
  }
  bool has_bow() const { return has_bow_; }
  const place::BowVector& bow() const { return bow_; }
  const feature::FeatureGroups& bow_groups() const { return *bow_groups_; }
  // Shared and never changed once set: a reader may hold it without the map lock.
  const std::shared_ptr<const feature::FeatureGroups>& bow_groups_ptr() const { return bow_groups_; }

  // Median depth of the observed points (scale normalization at initialization).
  double median_depth() const;

 private:
  void sort_connections();
  void erase_child(const KeyFrame* child);
  void release_payload();

  uint64_t id_;
  size_t frame_index_;
  int64_t t_ns_;
  std::shared_ptr<const feature::FrameFeatures> features_;
  SE3 T_c_w_;
  std::vector<MapPointPtr> points_;
  KeyFrameLinkMap<int> connections_;
  std::vector<std::pair<int, KeyFrameLink>> ordered_;  // by decreasing weight
  KeyFrameLink parent_;
  KeyFrameLinkSet children_;
  KeyFrameLinkSet loop_edges_;
  bool bad_ = false;
  bool root_ = false;
  SE3 T_c_parent_;
  place::BowVector bow_;
  std::shared_ptr<const feature::FeatureGroups> bow_groups_ = std::make_shared<const feature::FeatureGroups>();
  bool has_bow_ = false;
};

using KeyFramePtr = std::shared_ptr<KeyFrame>;

}  // namespace darkslam::map
