#include "io/dataset.h"

#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "common/error.h"
#include "io/text.h"
#ifdef DARKSLAM_HAVE_BAG
#include "io/bag.h"
#endif

namespace fs = std::filesystem;

namespace darkslam::io {

std::string to_string(DatasetKind kind) {
  switch (kind) {
    case DatasetKind::Tum: return "tum";
    case DatasetKind::Euroc: return "euroc";
    case DatasetKind::Kitti: return "kitti";
    case DatasetKind::Folder: return "folder";
    case DatasetKind::Video: return "video";
    case DatasetKind::Live: return "live";
    case DatasetKind::Bag: return "bag";
  }
  return "?";
}

std::string Dataset::name() const {
  fs::path p = root_;
  if (p.filename().empty()) p = p.parent_path();
  if (kind_ == DatasetKind::Euroc && p.filename() == "mav0") p = p.parent_path();
  return p.filename().string();
}

cv::Mat Dataset::conform(cv::Mat image, const std::string& what) {
  if (image.empty()) throw Error(fmt::format("cannot read image {}", what));
  if (image.depth() != CV_8U) {
    // 16-bit or float images are scaled to 8 bits (e.g. 16-bit PNG from machine-vision cameras).
    double scale = image.depth() == CV_16U ? 1.0 / 257.0 : (image.depth() == CV_32F ? 255.0 : 1.0);
    image.convertTo(image, CV_8U, scale);
  }
  if (image.channels() == 4) cv::cvtColor(image, image, cv::COLOR_BGRA2BGR);
  if (options_.color == ColorMode::Gray && image.channels() == 3) cv::cvtColor(image, image, cv::COLOR_BGR2GRAY);
  if (options_.color == ColorMode::Color && image.channels() == 1) cv::cvtColor(image, image, cv::COLOR_GRAY2BGR);
  const cv::Size size = image.size();
  if (!options_.expected_size.empty() && size != options_.expected_size) {
    throw Error(fmt::format("image {} is {}x{}, expected {}x{} (Camera.width/height)", what, size.width, size.height,
                            options_.expected_size.width, options_.expected_size.height));
  }
  if (first_size_.empty()) {
    first_size_ = size;
  } else if (size != first_size_ && !options_.mixed_sizes) {
    throw Error(fmt::format("image {} is {}x{}, but the first frame of the sequence is {}x{}", what, size.width,
                            size.height, first_size_.width, first_size_.height));
  }
  return image;
}

ImageListDataset::ImageListDataset(DatasetKind kind, fs::path root, const DatasetOptions& options)
    : Dataset(kind, std::move(root)) {
  options_ = options;
}

void ImageListDataset::validate_entries(const fs::path& list_file, const std::vector<size_t>& lines) {
  for (size_t i = 0; i < entries_.size(); ++i) {
    const size_t line = i < lines.size() ? lines[i] : 0;
    if (i > 0 && entries_[i].t_ns <= entries_[i - 1].t_ns) {
      throw ParseError(list_file, line,
                       fmt::format("timestamp {} does not increase (previous {})", format_seconds(entries_[i].t_ns),
                                   format_seconds(entries_[i - 1].t_ns)));
    }
    std::error_code ec;
    if (!fs::exists(root_ / entries_[i].relative_path, ec)) {
      throw ParseError(list_file, line, fmt::format("image not found: {}", (root_ / entries_[i].relative_path).string()));
    }
  }
}

Frame ImageListDataset::load(size_t index) {
  if (index >= entries_.size()) fail("frame index {} out of range (sequence has {} frames)", index, entries_.size());
  Frame f;
  f.index = index;
  f.t_ns = entries_[index].t_ns;
  f.path = root_ / entries_[index].relative_path;
  const int flags = options_.color == ColorMode::Gray ? cv::IMREAD_GRAYSCALE
                    : options_.color == ColorMode::Color ? cv::IMREAD_COLOR
                                                         : (cv::IMREAD_ANYCOLOR | cv::IMREAD_ANYDEPTH);
  cv::Mat image;
  try {
    image = cv::imread(f.path.string(), flags);
  } catch (const cv::Exception& e) {
    throw Error(fmt::format("cannot read image {}: {}", f.path.string(), e.what()));
  }
  f.image = conform(std::move(image), f.path.string());
  return f;
}

std::optional<Frame> ImageListDataset::next() {
  if (cursor_ >= entries_.size()) return std::nullopt;
  return load(cursor_++);
}

bool is_image_file(const fs::path& path) {
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  for (const char* e : {".png", ".jpg", ".jpeg", ".bmp", ".tif", ".tiff", ".pgm", ".ppm", ".pnm", ".webp"}) {
    if (ext == e) return true;
  }
  return false;
}

bool is_video_file(const fs::path& path) {
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  for (const char* e : {".avi", ".mp4", ".mkv", ".mov", ".webm", ".m4v", ".mpg", ".mpeg", ".wmv", ".flv", ".ogv"}) {
    if (ext == e) return true;
  }
  return false;
}

bool bag_support() {
#ifdef DARKSLAM_HAVE_BAG
  return true;
#else
  return false;
#endif
}

namespace {

bool is_bag_file(const fs::path& path) {
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  return ext == ".bag";
}

// "bag:FILE[:TOPIC]" (the text after "bag:"): FILE when it exists as given, else split at the
// last ':' into FILE and TOPIC.
std::unique_ptr<Dataset> open_bag_spec(const std::string& text, const DatasetOptions& options) {
  std::string file = text, topic;
  std::error_code ec;
  const size_t colon = text.rfind(':');
  if (!fs::exists(text, ec) && colon != std::string::npos) {
    file = text.substr(0, colon);
    topic = text.substr(colon + 1);
  }
  if (file.empty()) fail("empty bag file in 'bag:{}' (expected bag:FILE or bag:FILE:TOPIC)", text);
#ifdef DARKSLAM_HAVE_BAG
  return open_bag(file, topic, options);
#else
  (void)options;
  fail("cannot read bag {}: this darkslam was built without ROS bag support (scripts/install-deps installs "
       "librosbag-storage-dev; then rebuild)",
       file);
#endif
}

}  // namespace

std::optional<DatasetKind> detect_dataset_kind(const fs::path& path) {
  std::error_code ec;
  if (fs::is_regular_file(path, ec)) {
    if (is_video_file(path)) return DatasetKind::Video;
    if (is_bag_file(path)) return DatasetKind::Bag;
    return std::nullopt;
  }
  if (!fs::is_directory(path, ec)) return std::nullopt;
  if (fs::exists(path / "rgb.txt")) return DatasetKind::Tum;
  if (fs::exists(path / "mav0" / "cam0" / "data.csv") || fs::exists(path / "cam0" / "data.csv")) {
    return DatasetKind::Euroc;
  }
  if (fs::exists(path / "times.txt") && fs::is_directory(path / "image_0")) return DatasetKind::Kitti;
  for (const auto& entry : fs::directory_iterator(path, ec)) {
    if (entry.is_regular_file() && is_image_file(entry.path())) return DatasetKind::Folder;
  }
  return std::nullopt;
}

std::unique_ptr<Dataset> open_dataset(const std::string& spec, const DatasetOptions& options) {
  if (spec.empty()) {
    fail("empty dataset spec (expected tum:PATH, euroc:PATH, kitti:PATH, folder:PATH, video:FILE, bag:FILE[:TOPIC], "
         "camera:N, gst:PIPELINE or PATH)");
  }
  // Live sources name a device or a pipeline, not a path.
  if (spec.rfind("camera:", 0) == 0) return open_camera(spec.substr(7), options);
  if (spec.rfind("gst:", 0) == 0) return open_gstreamer(spec.substr(4), options);
  if (spec.rfind("bag:", 0) == 0) return open_bag_spec(spec.substr(4), options);
  std::string prefix, path_text = spec;
  const size_t colon = spec.find(':');
  std::error_code ec;
  if (colon != std::string::npos && colon > 1 && !fs::exists(spec, ec)) {
    prefix = spec.substr(0, colon);
    path_text = spec.substr(colon + 1);
    const bool known = prefix == "tum" || prefix == "euroc" || prefix == "kitti" || prefix == "folder" || prefix == "video";
    if (!known) {
      fail("unknown dataset type '{}' in '{}' (expected tum, euroc, kitti, folder, video, bag, camera or gst)", prefix,
           spec);
    }
  }
  const fs::path path(path_text);
  if (!fs::exists(path, ec)) fail("dataset not found: {}", path.string());
  if (prefix.empty()) {
    const auto kind = detect_dataset_kind(path);
    if (!kind) {
      fail("cannot tell the layout of {}: expected rgb.txt (TUM), mav0/cam0/data.csv (EuRoC), image_0/ and "
           "times.txt (KITTI), image files (folder), a video file or a .bag file; or name it, e.g. tum:{}",
           path.string(), path.string());
    }
    prefix = to_string(*kind);
  }
  if (prefix == "video") return open_video(path, options);
  if (prefix == "bag") return open_bag_spec(path.string(), options);
  if (!fs::is_directory(path)) fail("{} dataset must be a directory: {}", prefix, path.string());
  if (prefix == "tum") return open_tum(path, options);
  if (prefix == "euroc") return open_euroc(path, options);
  if (prefix == "kitti") return open_kitti(path, options);
  return open_folder(path, options);
}

}  // namespace darkslam::io
