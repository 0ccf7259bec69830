#include "view/run_folder.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <cmath>
#include <map>

#include "common/error.h"
#include "eval/evaluate_files.h"
#include "io/state_log.h"
#include "io/text.h"
#include "io/trajectory.h"
#include "map/map_io.h"
#include "map/map_view.h"
#include "view/state_json.h"

namespace fs = std::filesystem;

namespace darkslam::view {
namespace {

void require_folder(const fs::path& dir) {
  std::error_code ec;
  if (!fs::exists(dir, ec)) fail("run folder not found: {}", dir.string());
  if (!fs::is_directory(dir, ec)) fail("{} is not a folder (expected a darkslam run --out folder)", dir.string());
  fs::directory_iterator it(dir, ec);
  if (ec) fail("run folder {} cannot be read: {}", dir.string(), ec.message());
}

fs::path required_file(const fs::path& dir, const char* name) {
  const fs::path f = dir / name;
  std::error_code ec;
  if (!fs::is_regular_file(f, ec)) {
    fail("{} not found: {} does not look like a darkslam run folder (trajectory.txt, keyframes.txt, states.txt, "
         "summary.json)",
         f.string(), dir.string());
  }
  return f;
}

nlohmann::json read_summary(const fs::path& file) {
  try {
    return nlohmann::json::parse(io::read_file(file));
  } catch (const nlohmann::json::exception& e) {
    fail("{}: not valid JSON ({})", file.string(), e.what());
  }
}

// diagnostics.txt: "timestamp state exposure_dn noise_dn gain gamma keypoints inliers".
nlohmann::json read_diagnostics(const fs::path& file) {
  std::vector<float> exposure, noise, gain;
  std::vector<int> keypoints, inliers;
  io::LineReader in(file);
  std::string line;
  while (in.next(line)) {
    const auto f = io::LineReader::split(line, false);
    if (f.size() != 8) in.fail(fmt::format("expected 8 fields (timestamp state exposure_dn noise_dn gain gamma "
                                           "keypoints inliers), got {}", f.size()));
    exposure.push_back(static_cast<float>(in.to_double(f[2], "exposure_dn")));
    noise.push_back(static_cast<float>(in.to_double(f[3], "noise_dn")));
    gain.push_back(static_cast<float>(in.to_double(f[4], "gain")));
    keypoints.push_back(static_cast<int>(in.to_int64(f[6], "keypoints")));
    inliers.push_back(static_cast<int>(in.to_int64(f[7], "inliers")));
  }
  for (auto* v : {&exposure, &noise, &gain}) {
    for (float& x : *v) x = std::isfinite(x) ? x : 0.0f;  // "nan" for methods that do not measure
  }
  return {{"exposure_dn", exposure}, {"noise_dn", noise}, {"gain", gain}, {"keypoints", keypoints},
          {"inliers", inliers}};
}

// The saved map: --map, else the file summary.json names (absolute, relative to the folder, or
// to the working directory, as it was given to the run).
fs::path map_file(const RunFolderOptions& o, const nlohmann::json& summary) {
  if (!o.map.empty()) return o.map;
  if (!summary.contains("saved_map") || !summary["saved_map"].contains("file")) return {};
  const fs::path f = summary["saved_map"]["file"].get<std::string>();
  std::error_code ec;
  for (const fs::path& p : {f.is_absolute() ? f : o.dir / f.filename(), f}) {
    if (fs::is_regular_file(p, ec)) return p;
  }
  spdlog::warn("the run saved its map to {}, which is not there any more: no map points drawn", f.string());
  return {};
}

void add_map(const fs::path& file, nlohmann::json& j) {
  map::MapLoadOptions lo;
  lo.check_identity = false;  // drawn, not tracked in
  map::MapFileInfo info;
  const auto m = map::load_map(file, geometry::PinholeCamera(), lo, &info);
  const map::MapView v = map::view_of(*m);
  j["map_file"] = file.string();
  j["map_id"] = info.map_id;
  j["points"] = points_json(v);
  j["map_keyframes"] = keyframes_json(v);
  j["edges"] = edges_json(v);
  j["loops"] = v.loops.size();
}

// The ground truth aligned as `darkslam eval` aligns it, drawn in the run's world.
void add_ground_truth(const RunFolderOptions& o, const io::Trajectory& est, nlohmann::json& j) {
  eval::EvalFiles files;
  files.est = (o.dir / "trajectory.txt").string();
  files.gt = o.gt;
  files.states = (o.dir / "states.txt").string();
  files.frames = files.states;  // ground truth outside the run's frames is not the run's (TUM's starts early)
  const eval::EvalFileResult r = eval::evaluate_files(files, eval::EvalOptions{});
  const eval::Sim3& S_gt_est = r.result.alignment;  // p_gt = s R p_est + t
  std::vector<Vec3> gt_w;
  gt_w.reserve(r.gt.size());
  for (const auto& p : r.gt) gt_w.push_back(S_gt_est.R.transpose() * (p.T_w_c.translation() - S_gt_est.t) / S_gt_est.s);
  std::map<int64_t, double> error_at;
  for (size_t i = 0; i < r.result.errors.size(); ++i) error_at[r.result.errors.t_ns[i]] = r.result.errors.trans_m[i];
  nlohmann::json error = nlohmann::json::array();
  for (const auto& p : est) {
    const auto it = error_at.find(p.t_ns);
    error.push_back(it == error_at.end() ? nlohmann::json(nullptr) : nlohmann::json(static_cast<float>(it->second)));
  }
  j["gt"] = {{"file", o.gt}, {"xyz", xyz_json(gt_w)}};
  j["trajectory"]["error_m"] = std::move(error);
  j["eval"] = {{"ate_rmse_m", r.result.ate_m.rmse}, {"matched", r.result.matched}, {"cr", r.result.cr.cr},
               {"align", "sim3"}, {"scale", S_gt_est.s}};
}

}  // namespace

nlohmann::json load_run_folder(const RunFolderOptions& o) {
  require_folder(o.dir);
  const io::Trajectory est = io::read_trajectory(required_file(o.dir, "trajectory.txt"), io::TrajectoryFormat::Tum);
  const io::Trajectory kfs = io::read_trajectory(required_file(o.dir, "keyframes.txt"), io::TrajectoryFormat::Tum);
  const auto states = io::read_state_log(required_file(o.dir, "states.txt"));
  const nlohmann::json summary = read_summary(required_file(o.dir, "summary.json"));

  nlohmann::json j = {{"mode", "finished"}, {"run", o.dir.string()}, {"frames", states.size()}};
  std::vector<Vec3> p_w;
  std::vector<double> t_s;
  for (const auto& p : est) {
    p_w.push_back(p.T_w_c.translation());
    t_s.push_back(p.t_s());
  }
  j["trajectory"] = {{"t_s", t_s}, {"xyz", xyz_json(p_w)}};
  std::vector<uint64_t> kf_index;
  std::vector<SE3> kf_pose;
  for (const auto& p : kfs) {
    kf_index.push_back(kf_index.size());
    kf_pose.push_back(p.T_w_c);
  }
  j["keyframes"] = keyframes_json(kf_index, kf_pose);
  std::vector<int> state;
  for (const auto& s : states) state.push_back(static_cast<int>(s.state));
  j["series"] = {{"state", state}};
  if (fs::is_regular_file(o.dir / "diagnostics.txt")) j["series"]["light"] = read_diagnostics(o.dir / "diagnostics.txt");
  for (const char* key : {"dataset", "enhancer", "timing_ms", "frames_tracked", "trajectory_map", "map_points"}) {
    if (summary.contains(key)) j["summary"][key] = summary[key];
  }
  if (summary.contains("loop_closing")) j["summary"]["loops"] = summary["loop_closing"]["loops"];
  if (!states.empty()) {
    j["frame"] = {{"index", states.size() - 1},
                  {"t_s", static_cast<double>(states.back().t_ns) * 1e-9},
                  {"state", io::to_string(states.back().state)},
                  {"map_id", states.back().map_id}};
  }
  if (const fs::path m = map_file(o, summary); !m.empty()) add_map(m, j);
  if (!o.gt.empty()) add_ground_truth(o, est, j);
  return j;
}

}  // namespace darkslam::view
