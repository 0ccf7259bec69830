// Loop detection for loop closing (Mur-Artal et al. 2015, Sec. VII-A/B; ORB-SLAM2's DetectLoop
// and ComputeSim3), with no thread and no map changes of its own:
//
// detect(): bag-of-words candidates from the map's keyframe database scoring above the lowest
//   score of the keyframe's covisible neighbours, not connected to it, grouped with their
//   covisible keyframes; a candidate is accepted once groups that share keyframes were found
//   for 3 consecutive keyframes (covisibility consistency, as the ORB-SLAM paper states it;
//   ORB-SLAM2's code counts one more, 4 keyframes).
// verify(): BoW-guided matches between map points -> Sim(3) RANSAC -> more matches by projecting
//   with the Sim(3) -> Sim(3) refinement (>= 20 inliers) -> the loop keyframe's covisible points
//   projected into the current keyframe (>= 40 matches in all). It works on a copy of what it
//   reads (copy_for_verification, taken under the map lock) and needs no lock itself.
#pragma once

#include <cstdint>
#include <functional>
#include <unordered_map>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "common/sim3.h"
#include "geometry/camera.h"
#include "map/map.h"
#include "place/vocabulary.h"
#include "slam/options.h"  // LoopDetectorOptions

namespace darkslam::slam {

struct LoopMatch {
  map::KeyFramePtr keyframe;  // the current keyframe
  map::KeyFramePtr loop_keyframe;
  Sim3 S_c_w;  // the current keyframe's pose in the loop keyframe's world (its corrected pose)
  SE3 T_c_w;   // its pose in its own map when the match was verified (what S_c_w corrects)
  std::vector<map::MapPointPtr> matched;      // per keypoint of the current keyframe: a loop point or null
  std::vector<map::MapPointPtr> loop_points;  // points of the loop keyframe and its covisible keyframes
  int sim3_inliers = 0;
  int matches = 0;  // non-null entries of `matched`
};


// What verify() reads of the map, copied under the lock (copy_for_verification) so that the
// Sim(3) RANSACs, refinements and projection searches run without it. A point seen by several
// copied keyframes is one entry of `points`.
struct VerificationCopy {
  struct Point {
    map::MapPointPtr point;  // for the match; nothing is read through it without the lock
    map::PointGeometry geometry;
    map::Descriptor descriptor{};
  };
  struct Keyframe {
    map::KeyFramePtr keyframe;  // for the match and its id and frame index, which never change
    SE3 T_c_w;
    std::shared_ptr<const feature::FrameFeatures> features;        // shared: never changed
    std::shared_ptr<const feature::FeatureGroups> bow_groups;      // shared: never changed
    std::vector<int> point_of;  // per keypoint: its point's index in `points`, -1 if none or bad
    int point(size_t keypoint) const { return point_of[keypoint]; }
  };
  std::vector<Point> points;
  std::unordered_map<const map::MapPoint*, size_t> index;  // of `points` (each holds its point)
  Keyframe current;
  std::vector<Keyframe> candidates;  // those not bad and with a bag of words, in order
  // The points of the accepted candidate and of its covisible keyframes (indices, each once),
  // copied only for a candidate that passed the Sim(3) refinement.
  std::vector<size_t> neighbourhood;
};

// `lock` holds the maps of `kf` and of the candidates.
VerificationCopy copy_for_verification(const map::MapGuard& lock, const map::KeyFramePtr& kf,
                                       const std::vector<map::KeyFramePtr>& candidates);
// Fills copy.neighbourhood for candidate `c` (`lock` holds its map).
void copy_neighbourhood(const map::MapGuard& lock, VerificationCopy& copy, size_t c);
// How verify() gets a neighbourhood: the caller locks the candidate's map and calls
// copy_neighbourhood.
using NeighbourhoodCopier = std::function<void(VerificationCopy& copy, size_t candidate)>;

class LoopDetector {
 public:
  LoopDetector(const geometry::PinholeCamera& camera, std::shared_ptr<const place::Vocabulary> vocabulary,
               const LoopDetectorOptions& options);

  // Consistent loop candidates for `kf` (empty: none); `lock` holds `map`.
  std::vector<map::KeyFramePtr> detect(const map::MapGuard& lock, const map::Map& map, const map::KeyFramePtr& kf);
  // Geometric verification of the copied candidates, without the lock except inside
  // fetch_neighbourhood (once, for the candidate that passes the Sim(3) refinement); `why` says
  // why none passed.
  std::optional<LoopMatch> verify(VerificationCopy& copy, const NeighbourhoodCopier& fetch_neighbourhood,
                                  std::string& why) const;

  // The vocabulary's L1 score of two bags of words.
  double score(const place::BowVector& a, const place::BowVector& b) const { return vocabulary_->score(a, b); }
  // A loop was closed at this keyframe (detection pauses for keyframes_after_loop keyframes).
  void loop_closed_at(uint64_t keyframe_id);
  // Forget the consistency groups and the last loop (the map changed).
  void reset();

 private:
  // A candidate that passed the Sim(3) refinement (matched: per keypoint of the current
  // keyframe, a point index of the copy or -1): more matches by projecting the candidate's
  // neighbourhood; the loop when there are enough.
  std::optional<LoopMatch> accept(const VerificationCopy& copy, const VerificationCopy::Keyframe& candidate,
                                  const Sim3& S_1_2, int sim3_inliers, std::vector<int> matched,
                                  std::string& why) const;  // copy.neighbourhood: the candidate's

  struct ConsistentGroup {
    std::set<uint64_t> keyframes;
    int consistency = 0;
  };

  const geometry::PinholeCamera& camera_;
  std::shared_ptr<const place::Vocabulary> vocabulary_;
  LoopDetectorOptions options_;
  std::vector<ConsistentGroup> groups_;
  std::optional<uint64_t> last_loop_keyframe_;
};

}  // namespace darkslam::slam
