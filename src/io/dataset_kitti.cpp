// KITTI odometry layout: image_0/NNNNNN.png, times.txt (seconds, one per frame), optional
// calib.txt (P0 gives the rectified intrinsics), optional poses in PATH/poses.txt or, in the
// official tree (sequences/SS/...), poses/SS.txt beside the sequences folder.
#include <fmt/format.h>

#include "common/error.h"
#include "io/dataset.h"
#include "io/text.h"

namespace fs = std::filesystem;

namespace darkslam::io {

namespace {

class KittiDataset : public ImageListDataset {
 public:
  KittiDataset(const fs::path& root, const DatasetOptions& options)
      : ImageListDataset(DatasetKind::Kitti, root, options) {
    const fs::path times = root / "times.txt";
    LineReader reader(times);
    std::string line;
    std::vector<size_t> lines;
    std::vector<int64_t> times_ns;
    while (reader.next(line)) {
      const auto f = LineReader::split(line, false);
      if (f.size() != 1) reader.fail(fmt::format("expected one timestamp in seconds, got {} fields", f.size()));
      const int64_t t_ns = reader.to_seconds_ns(f[0], "timestamp");
      entries_.push_back({t_ns, fs::path("image_0") / fmt::format("{:06d}.png", entries_.size())});
      times_ns.push_back(t_ns);
      lines.push_back(reader.line_number());
    }
    if (entries_.empty()) throw Error(fmt::format("{}: no timestamps", times.string()));
    validate_entries(times, lines);
    metadata_.push_back("times.txt");

    if (fs::exists(root / "calib.txt")) {
      metadata_.push_back("calib.txt");
      LineReader calib(root / "calib.txt");
      while (calib.next(line)) {
        const auto f = LineReader::split(line, false);
        if (f.empty() || f[0] != "P0:") continue;
        if (f.size() != 13) calib.fail(fmt::format("P0: expected 12 numbers, got {}", f.size() - 1));
        CameraParams c;
        c.fx = calib.to_double(f[1], "P0[0,0]");
        c.cx = calib.to_double(f[3], "P0[0,2]");
        c.fy = calib.to_double(f[6], "P0[1,1]");
        c.cy = calib.to_double(f[7], "P0[1,2]");
        c.rgb = false;
        camera_ = c;
      }
    }
    fs::path poses = root / "poses.txt";
    if (!fs::exists(poses)) {
      const fs::path seq_dir = fs::absolute(root).lexically_normal();
      const fs::path name = seq_dir.filename().empty() ? seq_dir.parent_path().filename() : seq_dir.filename();
      const fs::path base = seq_dir.filename().empty() ? seq_dir.parent_path() : seq_dir;
      poses = base.parent_path().parent_path() / "poses" / (name.string() + ".txt");
    } else {
      metadata_.push_back("poses.txt");
    }
    if (fs::exists(poses)) ground_truth_ = read_trajectory(poses, TrajectoryFormat::Kitti, &times_ns);
  }
};

}  // namespace

std::unique_ptr<ImageListDataset> open_kitti(const fs::path& root, const DatasetOptions& options) {
  if (!fs::is_directory(root / "image_0")) fail("KITTI dataset {}: expected image_0/", root.string());
  return std::make_unique<KittiDataset>(root, options);
}

}  // namespace darkslam::io
