// DarkSLAM's public C++ API: monocular visual SLAM that keeps working in low light.
//
//   darkslam::System slam("settings.yaml");          // ORB-SLAM2 settings (Camera.*, ORBextractor.*)
//   for (each image) {
//     darkslam::TrackResult r = slam.track(image, t_ns);  // 8-bit gray or BGR, increasing t_ns
//     if (r.T_w_c) use(*r.T_w_c);                       // camera-to-world, 4x4
//   }
//   slam.finish();                                    // mapping finishes, final bundle adjustment
//   auto poses = slam.trajectory();                   // one pose per tracked frame (after finish(), also
//                                                     // the initialization's reference, ROTATION_ONLY)
//
// Everything behind this header (src/) is private; the library is libdarkslam.so, found with
// find_package(DarkSLAM) as the target DarkSLAM::darkslam. The pipeline is the one of
// `darkslam run`: with the same settings, options and frames, the same poses.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <opencv2/core/mat.hpp>
#include <optional>
#include <string>
#include <vector>

// What libdarkslam.so exports (everything else in it is hidden).
#define DARKSLAM_API __attribute__((visibility("default")))

namespace darkslam {

// The library's version, "MAJOR.MINOR.PATCH".
DARKSLAM_API std::string version();

enum class TrackingState { NotInitialized, Ok, Lost, RotationOnly };
// NOT_INITIALIZED, OK, LOST, ROTATION_ONLY (as in states.txt).
DARKSLAM_API std::string to_string(TrackingState state);

struct Options {
  std::string enhancer = "auto";  // low-light enhancement spec (`darkslam enhance --list`)
  std::string models;             // learned enhancers' weights (empty: $DARKSLAM_MODELS, ../shared/models)
  // Bag-of-words vocabulary file (empty: the settings' DarkSLAM.vocabulary, else the installed
  // one or $DARKSLAM_VOCAB; "none": no relocalization by words, no loop closing).
  std::string vocabulary;
  uint64_t seed = 0;            // RANSAC sampling
  bool mapping_thread = true;   // false: mapping and loop closing inline (slower, deterministic)
  bool loop_closing = true;
  // With the mapping thread: while mapping works on a keyframe, track() waits until the frame is
  // due by its timestamp (since the keyframe's), as darkslam run does offline, so that frames fed
  // faster than real time do not starve mapping. A live camera's frames are due when they arrive:
  // they never wait.
  bool pace_to_mapping = true;
  std::string load_map;         // start in this saved map (tracking begins LOST and relocalizes)
  bool localize_only = false;   // with load_map: no new keyframes or maps
};

// Pinhole intrinsics with radial-tangential distortion (OpenCV order), as ORB-SLAM2's Camera.* keys.
struct Camera {
  double fx = 0, fy = 0, cx = 0, cy = 0;
  double k1 = 0, k2 = 0, p1 = 0, p2 = 0, k3 = 0;
  int width = 0, height = 0;  // 0: taken from the first frame
  double fps = 0;             // 0: 30 Hz assumed
};

struct TrackResult {
  TrackingState state = TrackingState::NotInitialized;
  std::optional<Eigen::Matrix4d> T_w_c;  // camera-to-world when state is OK
  int map_id = -1;                       // the map tracked in (-1: none yet)
  size_t keypoints = 0;
  int inliers = 0;
  double enhance_ms = 0, extract_ms = 0, track_ms = 0;
};

struct StampedPose {
  int64_t t_ns = 0;
  Eigen::Matrix4d T_w_c = Eigen::Matrix4d::Identity();
};

struct MapPoint {
  uint64_t id = 0;
  Eigen::Vector3d p_w = Eigen::Vector3d::Zero();  // in the map's frame
  int observations = 0;                           // keyframes that see it
};

class DARKSLAM_API System {
 public:
  // settings_file: an ORB-SLAM2 settings YAML with the intrinsics (Camera.fx/fy/cx/cy); Error
  // (std::runtime_error) naming the file and key when it is unreadable or has none.
  explicit System(const std::string& settings_file, const Options& options = {});
  // Without a settings file: the intrinsics given, every other setting at its default.
  explicit System(const Camera& camera, const Options& options = {});
  ~System();
  System(const System&) = delete;
  System& operator=(const System&) = delete;

  // Tracks one frame: 8-bit gray or BGR, the camera's size, timestamps increasing (ns).
  TrackResult track(const cv::Mat& image, int64_t t_ns);
  // Lets mapping and loop closing finish, then the final global bundle adjustment. track()
  // may not be called after it.
  void finish();

  // After finish(): one pose per tracked frame of the run's trajectory map, and per frame placed
  // when the map initialized (its reference frame at the origin, the ROTATION_ONLY frames that
  // rotated about it), recomposed from the final keyframes (as darkslam run's trajectory.txt).
  // Before: the tracked frames' poses as each was tracked.
  std::vector<StampedPose> trajectory() const;
  // Keyframe poses of that map, in time order.
  std::vector<StampedPose> keyframes() const;
  // The points of the current map, in id order (a copy: safe while mapping runs).
  std::vector<MapPoint> map_points() const;
  int n_maps() const;
  // Writes the current map to `file` (see README, "Saving and loading maps"); returns its size
  // in bytes.
  size_t save_map(const std::string& file);
  // Writes darkslam run's outputs (trajectory.txt, states.txt, diagnostics.txt, keyframes.txt,
  // summary.json) into `out_dir` (created), after finish(); returns summary.json's text.
  std::string write_outputs(const std::string& out_dir) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Enhances one 8-bit gray or BGR image with the method `spec`; returns the 8-bit gray image
// feature extraction would see.
DARKSLAM_API cv::Mat enhance_image(const cv::Mat& image, const std::string& spec, const std::string& models = "");

// darkslam eval on two trajectory files (TUM, KITTI or EuRoC formats): the JSON that
// `darkslam eval --json` writes (ATE, AOE, RPE, CR, ...), with its defaults. dataset (optional)
// crops to the sequence's frames; states (optional) adds the tracking summary.
DARKSLAM_API std::string evaluate(const std::string& ground_truth, const std::string& estimate, const std::string& dataset = "",
                     const std::string& states = "");

// A recorded sequence or live source read as darkslam run reads it (tum:PATH, euroc:PATH,
// kitti:PATH, folder:PATH, video:FILE, bag:FILE[:TOPIC] (ROS 1), camera:N, gst:PIPELINE or PATH).
class DARKSLAM_API Dataset {
 public:
  explicit Dataset(const std::string& spec, double fps = 0);
  ~Dataset();
  Dataset(const Dataset&) = delete;
  Dataset& operator=(const Dataset&) = delete;
  struct Frame {
    cv::Mat image;
    int64_t t_ns = 0;
    size_t index = 0;
  };
  // The next frame, or nullopt at the end.
  std::optional<Frame> next();
  size_t size() const;  // 0 when unknown (live)
  // The dataset's own settings file (camera.yaml of a TUM layout), empty when it has none.
  std::string settings_file() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace darkslam
