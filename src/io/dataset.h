// Image sequences as one interface: frames in timestamp order plus optional ground truth.
//
// Readers: TUM RGB-D (rgb.txt, groundtruth.txt), EuRoC ASL (mav0/cam0), KITTI odometry
// (image_0/, times.txt, poses), a plain folder of images (--fps), video files, and live sources:
// a V4L2 camera or a GStreamer pipeline; ROS 1 bags (io/bag.h) when built with rosbag_storage.
// A spec is "tum:PATH", "euroc:PATH", "kitti:PATH", "folder:PATH", "video:FILE", "camera:N",
// "gst:PIPELINE", "bag:FILE[:TOPIC]", or a bare PATH whose layout is detected (FILE.bag: a bag).
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/core/mat.hpp>

#include "io/settings.h"
#include "io/trajectory.h"

namespace darkslam::io {

enum class DatasetKind { Tum, Euroc, Kitti, Folder, Video, Live, Bag };
std::string to_string(DatasetKind kind);

enum class ColorMode {
  AsIs,  // gray files stay 1 channel, colour files are BGR (alpha dropped)
  Gray,  // everything converted to 8-bit gray
  Color  // everything as 8-bit BGR
};

struct DatasetOptions {
  double fps = 0.0;             // folder: required; video: overrides container timestamps; camera: requested rate
  ColorMode color = ColorMode::AsIs;
  cv::Size expected_size;       // when non-empty, every frame must have this size
  // A collection of photos rather than a sequence (vocabulary training): frames may differ in
  // size (e.g. landscape and portrait photos in one folder).
  bool mixed_sizes = false;
  cv::Size capture_size;  // camera: requested frame size (empty: the device's default)
};

struct Frame {
  cv::Mat image;       // 8-bit, 1 or 3 channels (see ColorMode)
  int64_t t_ns = 0;    // timestamp
  size_t index = 0;    // 0-based position in the sequence
  std::filesystem::path path;  // image file (empty for video frames)
  double t_s() const { return static_cast<double>(t_ns) * 1e-9; }
};

// One image of a file-based sequence: its timestamp and its path relative to the dataset root.
struct ImageEntry {
  int64_t t_ns = 0;
  std::filesystem::path relative_path;
};

class Dataset {
 public:
  virtual ~Dataset() = default;
  DatasetKind kind() const { return kind_; }
  const std::filesystem::path& root() const { return root_; }
  // Short human-readable name (the folder or file name).
  std::string name() const;

  // Number of frames; for video the container's count, which may be 0 when unknown; 0 for live
  // sources.
  virtual size_t size() const = 0;
  // A stream (video file, bag or live source): frames have no files of their own.
  bool is_stream() const {
    return kind_ == DatasetKind::Video || kind_ == DatasetKind::Live || kind_ == DatasetKind::Bag;
  }
  // Frames a live source delivered that next() skipped because the caller was busy (it always
  // returns the newest); 0 for recorded datasets.
  virtual size_t frames_dropped() const { return 0; }
  // Next frame in timestamp order, or nullopt at the end. Throws Error naming the file for an
  // unreadable image, a frame whose size differs from the first one, or a timestamp that does
  // not increase.
  virtual std::optional<Frame> next() = 0;
  // Back to the first frame.
  virtual void rewind() = 0;

  const std::optional<Trajectory>& ground_truth() const { return ground_truth_; }
  // Intrinsics carried by the dataset itself (camera.yaml for TUM layouts written by us,
  // sensor.yaml for EuRoC, calib.txt for KITTI), if any.
  const std::optional<CameraParams>& camera() const { return camera_; }
  // An ORB-SLAM2 settings file the dataset carries (camera.yaml of the TUM layout), read as the
  // run's settings when none is given: its ORBextractor.* keys count, not only its intrinsics.
  const std::optional<std::filesystem::path>& settings_file() const { return settings_file_; }
  // Files of the layout besides the images (rgb.txt, groundtruth.txt, ...), relative to root;
  // writers of derived datasets copy them.
  const std::vector<std::filesystem::path>& metadata_files() const { return metadata_; }

 protected:
  Dataset(DatasetKind kind, std::filesystem::path root) : kind_(kind), root_(std::move(root)) {}
  // Applies ColorMode and the size checks; Error naming `what` otherwise.
  cv::Mat conform(cv::Mat image, const std::string& what);

  DatasetKind kind_;
  std::filesystem::path root_;
  DatasetOptions options_;
  std::optional<Trajectory> ground_truth_;
  std::optional<CameraParams> camera_;
  std::optional<std::filesystem::path> settings_file_;
  std::vector<std::filesystem::path> metadata_;
  cv::Size first_size_;
};

// A sequence of image files with known timestamps (all kinds but video): random access too.
class ImageListDataset : public Dataset {
 public:
  size_t size() const override { return entries_.size(); }
  std::optional<Frame> next() override;
  void rewind() override { cursor_ = 0; }
  // The next frame next() returns will be `index` (past the end: none).
  void seek(size_t index) { cursor_ = index < entries_.size() ? index : entries_.size(); }
  Frame load(size_t index);
  const std::vector<ImageEntry>& entries() const { return entries_; }

 protected:
  ImageListDataset(DatasetKind kind, std::filesystem::path root, const DatasetOptions& options);
  // Checks that entries exist and timestamps strictly increase; `list_file` names the source.
  void validate_entries(const std::filesystem::path& list_file, const std::vector<size_t>& lines);

  std::vector<ImageEntry> entries_;
  size_t cursor_ = 0;
};

// Opens a dataset from a spec (see the top of this file). Throws Error with a clear message for
// a missing path, an unknown prefix or an unrecognized layout.
std::unique_ptr<Dataset> open_dataset(const std::string& spec, const DatasetOptions& options = {});
// The layout of an existing path, or nullopt.
std::optional<DatasetKind> detect_dataset_kind(const std::filesystem::path& path);

// Readers, for callers that know the kind.
std::unique_ptr<ImageListDataset> open_tum(const std::filesystem::path& root, const DatasetOptions& options);
std::unique_ptr<ImageListDataset> open_euroc(const std::filesystem::path& root, const DatasetOptions& options);
std::unique_ptr<ImageListDataset> open_kitti(const std::filesystem::path& root, const DatasetOptions& options);
std::unique_ptr<ImageListDataset> open_folder(const std::filesystem::path& root, const DatasetOptions& options);
std::unique_ptr<Dataset> open_video(const std::filesystem::path& file, const DatasetOptions& options);
// Live sources (dataset_live.cpp): frames stamped at arrival by the system clock; next() blocks
// until a frame newer than the last one arrives, returns nullopt when the source ends or a stop
// was requested (common/interrupt.h). `device` is a V4L2 index ("0") or a device path
// (/dev/video0); `pipeline` a GStreamer pipeline that ends in appsink.
std::unique_ptr<Dataset> open_camera(const std::string& device, const DatasetOptions& options);
std::unique_ptr<Dataset> open_gstreamer(const std::string& pipeline, const DatasetOptions& options);

// True for file names with an image extension OpenCV reads (png, jpg, jpeg, bmp, tif, tiff,
// pgm, ppm, pnm, webp), case-insensitive.
bool is_image_file(const std::filesystem::path& path);
bool is_video_file(const std::filesystem::path& path);
// True when this build reads ROS 1 bags (rosbag_storage was found).
bool bag_support();

}  // namespace darkslam::io
