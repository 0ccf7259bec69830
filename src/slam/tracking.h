// Tracking (Mur-Artal et al. 2015, Sec. V), in the caller's thread: initialization, then per
// frame a motion-model or reference-keyframe pose, local-map tracking with pose-only
// optimization, and the keyframe decision. States NOT_INITIALIZED / OK / LOST; a lost tracker
// relocalizes in the same map, and starts a new map when that fails for too long.
#pragma once

#include <chrono>
#include <cstdint>
#include <deque>
#include <initializer_list>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "geometry/camera.h"
#include "io/state_log.h"
#include "map/map.h"
#include "optimize/pose_optimizer.h"
#include "place/vocabulary.h"
#include "slam/frame.h"
#include "slam/initializer.h"
#include "slam/motion_bound.h"
#include "slam/relocalizer.h"
#include "slam/frame_match_log.h"
#include "slam/local_mapping.h"
#include "slam/map_search.h"
#include "slam/options.h"

namespace darkslam::slam {

struct TrackOutcome {
  io::TrackingState state = io::TrackingState::NotInitialized;
  std::optional<SE3> T_c_w;
  int map_id = -1;
  int inliers = 0;
  bool new_keyframe = false;
  std::string note;  // initialization progress, loss reason, new map
  // When tracked: the reference keyframe and the pose relative to it, T_c_r = T_c_w * T_r_w^-1
  // (the trajectory is recomposed from these after loop closing moved the keyframes).
  map::KeyFramePtr reference_keyframe;
  SE3 T_c_r;
  // When tracked and refine_frame_poses: up to refine_max_observations inlier matches.
  std::vector<FrameMatch> matches;
  // When tracked: the keypoints (indices into the frame's features) matched to map points that
  // pose optimization kept (the viewer draws them apart from the others).
  std::vector<uint32_t> inlier_keypoints;
  // ROTATION_ONLY: the camera's rotation from the initialization's reference frame (its index).
  std::optional<size_t> rotation_reference_frame;
  Mat33 R_c_ref = Mat33::Identity();
  // The frame that initialized a map: the map's first keyframe, the initialization's reference.
  map::KeyFramePtr map_origin;
};

class Tracking {
 public:
  // vocabulary: nullptr for none (relocalization then matches by brute force).
  Tracking(const SlamOptions& options, const geometry::PinholeCamera& camera, LocalMapping& mapping,
           std::shared_ptr<const place::Vocabulary> vocabulary);

  // True while the next frame should be extracted with the initialization extractor.
  bool initializing() const { return state_ == io::TrackingState::NotInitialized; }
  TrackOutcome track(Frame frame);

  // Starts in a loaded map instead of an empty one (before the first frame): tracking begins
  // LOST in it and relocalizes against its keyframes. The map becomes map 0 of the run.
  void adopt_map(std::shared_ptr<map::Map> map);
  // Localization only: no new keyframes and no new maps; a lost tracker keeps relocalizing.
  void set_localize_only(bool on) { localize_only_ = on; }
  bool localize_only() const { return localize_only_; }

  const std::shared_ptr<map::Map>& map() const { return map_; }
  const std::vector<std::shared_ptr<map::Map>>& maps() const { return maps_; }
  // Whether map `map_id` was given up as too small (lost with 5 keyframes or fewer: ORB-SLAM2
  // resets then); its frames' poses are not part of the run's trajectory.
  bool discarded(int map_id) const { return discarded_maps_.count(map_id) > 0; }
  // Frame index at which the current map was initialized (for "time to initialize").
  std::optional<size_t> first_initialized_frame() const { return first_init_frame_; }

 private:
  bool initialize(Frame& frame, TrackOutcome& out);
  // origin: the map's first keyframe (the reference frame's) when it was created.
  bool create_initial_map(Frame& frame, const InitializationResult& init, std::string& why, map::KeyFramePtr& origin);
  // The last frame's points as the motion model needs them (position, descriptor, keypoint level
  // and angle), copied under the map lock so that its searches and pose solves run without it.
  struct LastFrameView {
    std::vector<map::MapPointPtr> points;
    std::vector<Vec3> p_w;
    std::vector<map::Descriptor> descriptors;
    std::vector<int> levels;
    std::vector<float> angles_deg;
  };
  LastFrameView last_frame_view(const map::MapGuard& lock) const;
  // Projects the last frame's points with the pose velocity * T_last_w (no lock: on the view).
  bool track_with_motion_model(const LastFrameView& view, Frame& frame, const SE3& velocity);
  // Projection search of the last frame's points from T_c_w (twice the radius when it finds too
  // few and `widen`), then the pose optimized on the matches; returns the inliers (0: too few).
  int search_from(const LastFrameView& view, Frame& frame, const SE3& T_c_w, const feature::ProjectionSearchOptions& so,
                  bool widen);
  // The reference keyframe's points as its BoW search and pose solve need them, copied under
  // the map lock (features and bag-of-words groups shared); empty when it is gone.
  struct ReferenceView {
    uint64_t id = 0;
    std::shared_ptr<const feature::FrameFeatures> features;
    std::shared_ptr<const feature::FeatureGroups> bow_groups;
    bool has_bow = false;
    std::vector<map::MapPointPtr> points;  // per keypoint (null: none or bad)
    std::vector<Vec3> p_w;
    std::vector<uint8_t> usable;
  };
  ReferenceView reference_view(const map::MapGuard& lock) const;
  bool track_reference_keyframe(const ReferenceView& reference, Frame& frame);
  // match_share: inliers over the local-map points predicted in view.
  bool track_local_map(Frame& frame, int& inliers, double& match_share);
  // A relocalization must match the local map about as well as tracking did: a place that only
  // looks alike (a repeated chart) matches the pattern and none of its surroundings. Empty when
  // confirmed (or without enough history), else why not.
  std::string unconfirmed_relocalization(double match_share) const;
  void remember_match_share(double match_share);
  // Undoes a relocalization the local map did not confirm (back to lost, or to the new map).
  void abandon_relocalization(const Frame& frame, const std::string& why, TrackOutcome& out);
  void update_local_map(const map::MapGuard& lock, const Frame& frame);
  // The local map's search as tracking needs it, copied under the map lock: every point not yet
  // matched that is predicted in view (prediction, descriptor, position), the positions of the
  // frame's matches, and the points to count as visible (matched or predicted; in_view counts
  // each once).
  // Points by raw pointer or by index into local_points_: local_points_ and the frame's matches
  // hold them until the counters are written back.
  struct LocalMapView {
    std::vector<PointPrediction> predictions;
    std::vector<size_t> query_points;  // index into local_points_
    std::vector<Vec3> query_p_w;
    std::vector<map::Descriptor> descriptors;
    std::vector<std::optional<Vec3>> p_w;  // per keypoint of the frame: its match's position
    std::vector<map::MapPoint*> visible;
    int in_view = 0;
  };
  LocalMapView local_map_view(const map::MapGuard& lock, const Frame& frame) const;
  // Matches the view's points by projection (no lock); their positions go into view.p_w.
  int search_local_points(LocalMapView& view, Frame& frame) const;
  // The frame's matches as pose observations at the given positions (per keypoint, null: no
  // match; index: their keypoints).
  std::vector<optimize::PoseObservation> observations_at(const Frame& frame, const std::vector<const Vec3*>& p_w,
                                                         std::vector<size_t>& index) const;
  int solve_pose(Frame& frame, const std::vector<optimize::PoseObservation>& obs, const std::vector<size_t>& index) const;
  bool need_new_keyframe(const Frame& frame, int inliers) const;
  void create_keyframe(Frame& frame);
  // Hands keyframes to local mapping.
  void insert_keyframes(std::initializer_list<map::KeyFramePtr> kfs);

  void start_new_map(const std::string& why);
  // While a new map started after a loss has not initialized, every frame is also relocalized
  // in the map that was lost (lost_map_); on success tracking goes back to it and the empty new
  // map is dropped. True when it went back (the frame is then tracked as relocalized).
  bool return_to_lost_map(Frame& frame, TrackOutcome& out);
  // Relocalization's pose check for map m: the pose must be reachable from m's last tracked one.
  PoseCheck reachable(const map::Map& m, const Frame& frame) const;
  // Before tracking a frame: the last frame's pose from its reference keyframe (which loop
  // closing or bundle adjustment may have moved), its fused points by their replacements.
  void update_last_frame(const map::MapGuard& lock);
  // After tracking: the frame's reference keyframe and pose relative to it, into `out`.
  void remember_reference(Frame& frame, TrackOutcome& out);
  // A tracked frame whose place is confirmed, for the motion bound.
  void observe_motion(const Frame& frame);
  // Computes frame.bow once; false without a vocabulary.
  bool ensure_bow(Frame& frame) const;
  // Sets the keyframe's bag of words (before it enters the map) when there is a vocabulary.
  void set_keyframe_bow(map::KeyFrame& kf, Frame& frame) const;

  const SlamOptions& options_;
  const geometry::PinholeCamera& camera_;
  LocalMapping& mapping_;
  std::shared_ptr<const place::Vocabulary> vocabulary_;
  Initializer initializer_;

  io::TrackingState state_ = io::TrackingState::NotInitialized;
  std::vector<std::shared_ptr<map::Map>> maps_;
  std::set<int> discarded_maps_;
  std::shared_ptr<map::Map> loaded_map_;  // adopt_map()'s, if any
  std::shared_ptr<map::Map> map_;
  std::shared_ptr<map::Map> lost_map_;  // the map given up for map_ while map_ is still empty
  Frame last_frame_;
  SE3 last_T_c_r_;  // the last frame relative to last_frame_.reference_keyframe
  std::optional<SE3> velocity_;  // T_cur_last of the last two tracked frames
  map::KeyFramePtr reference_kf_;
  map::KeyFramePtr last_kf_;
  size_t last_kf_frame_ = 0;
  std::vector<map::KeyFramePtr> local_kfs_;
  std::vector<map::MapPointPtr> local_points_;
  int lost_frames_ = 0;
  std::optional<size_t> last_reloc_frame_;
  // Where a lost camera can be (its last tracked pose and speeds); relocalizations are checked
  // against it.
  MotionBound motion_bound_;
  // Local-map match shares of the last frames tracked (not relocalized).
  size_t confirm_frames() const { return static_cast<size_t>(options_.search.relocalize_confirm_frames); }
  std::deque<double> match_shares_;
  // The empty new map given up by return_to_lost_map, until the relocalization is confirmed.
  std::shared_ptr<map::Map> returned_from_;
  std::optional<size_t> first_init_frame_;
  bool localize_only_ = false;
  bool frames_seen_ = false;
};

}  // namespace darkslam::slam
