// TUM RGB-D layout: rgb.txt ("timestamp filename"), optional groundtruth.txt (TUM trajectory)
// and optional camera.yaml (ORB-SLAM2 keys; written by our own tools).
#include <fmt/format.h>

#include "common/error.h"
#include "io/dataset.h"
#include "io/text.h"

namespace fs = std::filesystem;

namespace darkslam::io {

namespace {

class TumDataset : public ImageListDataset {
 public:
  TumDataset(const fs::path& root, const DatasetOptions& options)
      : ImageListDataset(DatasetKind::Tum, root, options) {
    const fs::path list = root / "rgb.txt";
    LineReader reader(list);
    std::string line;
    std::vector<size_t> lines;
    while (reader.next(line)) {
      const auto f = LineReader::split(line, false);
      if (f.size() != 2) reader.fail(fmt::format("expected 'timestamp filename', got {} fields", f.size()));
      entries_.push_back({reader.to_seconds_ns(f[0], "timestamp"), fs::path(std::string(f[1]))});
      lines.push_back(reader.line_number());
    }
    if (entries_.empty()) throw Error(fmt::format("{}: no frames listed", list.string()));
    validate_entries(list, lines);
    metadata_.push_back("rgb.txt");
    for (const char* extra : {"groundtruth.txt", "camera.yaml", "depth.txt", "accelerometer.txt"}) {
      if (fs::exists(root / extra)) metadata_.push_back(extra);
    }
    if (fs::exists(root / "groundtruth.txt")) {
      ground_truth_ = read_trajectory(root / "groundtruth.txt", TrajectoryFormat::Tum);
    }
    if (fs::exists(root / "camera.yaml")) {
      camera_ = Settings::load(root / "camera.yaml").camera();
      settings_file_ = root / "camera.yaml";
    }
  }
};

}  // namespace

std::unique_ptr<ImageListDataset> open_tum(const fs::path& root, const DatasetOptions& options) {
  return std::make_unique<TumDataset>(root, options);
}

}  // namespace darkslam::io
