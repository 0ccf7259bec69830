// EuRoC ASL layout: mav0/cam0/data.csv ("#timestamp [ns],filename", images in cam0/data/),
// mav0/cam0/sensor.yaml (intrinsics, distortion, T_BS), optional
// mav0/state_groundtruth_estimate0/data.csv (body pose). Ground truth is converted to camera
// poses, T_w_c = T_w_b * T_b_c, so it is comparable with a camera trajectory.
#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include "common/error.h"
#include "io/dataset.h"
#include "io/text.h"

namespace fs = std::filesystem;

namespace darkslam::io {

namespace {

std::vector<double> numbers(const YAML::Node& node, const fs::path& file, const char* key, size_t n) {
  const YAML::Node v = node[key];
  if (!v) throw Error(fmt::format("{}: missing key {}", file.string(), key));
  YAML::Node seq = v.IsMap() ? v["data"] : v;  // T_BS is {cols, rows, data: [...]}
  if (!seq || !seq.IsSequence() || seq.size() != n) {
    throw ParseError(file, static_cast<size_t>(v.Mark().line + 1), fmt::format("{}: expected {} numbers", key, n));
  }
  std::vector<double> out;
  for (const auto& x : seq) {
    try {
      out.push_back(x.as<double>());
    } catch (const YAML::Exception&) {
      throw ParseError(file, static_cast<size_t>(x.Mark().line + 1), fmt::format("{}: expected a number", key));
    }
  }
  return out;
}

class EurocDataset : public ImageListDataset {
 public:
  EurocDataset(const fs::path& root, const fs::path& mav0, const DatasetOptions& options)
      : ImageListDataset(DatasetKind::Euroc, root, options) {
    const fs::path rel_cam = fs::relative(mav0, root) / "cam0";
    const fs::path list = root / rel_cam / "data.csv";
    LineReader reader(list);
    std::string line;
    std::vector<size_t> lines;
    while (reader.next(line)) {
      const auto f = LineReader::split(line, true);
      if (f.size() != 2) reader.fail(fmt::format("expected 'timestamp [ns],filename', got {} fields", f.size()));
      entries_.push_back({reader.to_int64(f[0], "timestamp [ns]"), rel_cam / "data" / std::string(f[1])});
      lines.push_back(reader.line_number());
    }
    if (entries_.empty()) throw Error(fmt::format("{}: no frames listed", list.string()));
    validate_entries(list, lines);
    metadata_.push_back(rel_cam / "data.csv");

    SE3 T_b_c;
    const fs::path sensor = root / rel_cam / "sensor.yaml";
    if (fs::exists(sensor)) {
      metadata_.push_back(rel_cam / "sensor.yaml");
      YAML::Node node;
      try {
        node = YAML::LoadFile(sensor.string());
      } catch (const YAML::Exception& e) {
        throw ParseError(sensor, static_cast<size_t>(e.mark.line + 1), "invalid YAML: " + e.msg);
      }
      const auto T = numbers(node, sensor, "T_BS", 16);
      Mat34 m;
      for (int i = 0; i < 12; ++i) m(i / 4, i % 4) = T[static_cast<size_t>(i)];
      T_b_c = SE3::from_matrix(m);
      if (node["intrinsics"]) {
        const auto k = numbers(node, sensor, "intrinsics", 4);
        CameraParams c;
        c.fx = k[0], c.fy = k[1], c.cx = k[2], c.cy = k[3];
        if (node["distortion_coefficients"]) {
          const YAML::Node d = node["distortion_coefficients"];
          const auto dist = numbers(node, sensor, "distortion_coefficients", d.IsSequence() ? d.size() : 4);
          if (dist.size() >= 4) c.k1 = dist[0], c.k2 = dist[1], c.p1 = dist[2], c.p2 = dist[3];
          if (dist.size() >= 5) c.k3 = dist[4];
        }
        if (node["resolution"]) {
          const auto r = numbers(node, sensor, "resolution", 2);
          c.width = static_cast<int>(r[0]), c.height = static_cast<int>(r[1]);
        }
        if (node["rate_hz"]) c.fps = node["rate_hz"].as<double>();
        c.rgb = false;
        camera_ = c;
      }
    }
    const fs::path rel_gt = fs::relative(mav0, root) / "state_groundtruth_estimate0" / "data.csv";
    if (fs::exists(root / rel_gt)) {
      metadata_.push_back(rel_gt);
      Trajectory gt = read_trajectory(root / rel_gt, TrajectoryFormat::Euroc);
      for (auto& p : gt) p.T_w_c = p.T_w_c * T_b_c;
      ground_truth_ = std::move(gt);
    }
  }
};

}  // namespace

std::unique_ptr<ImageListDataset> open_euroc(const fs::path& root, const DatasetOptions& options) {
  fs::path mav0;
  if (fs::exists(root / "mav0" / "cam0" / "data.csv")) {
    mav0 = root / "mav0";
  } else if (fs::exists(root / "cam0" / "data.csv")) {
    mav0 = root;
  } else {
    fail("EuRoC dataset {}: expected mav0/cam0/data.csv", root.string());
  }
  return std::make_unique<EurocDataset>(root, mav0, options);
}

}  // namespace darkslam::io
