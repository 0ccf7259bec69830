#include "bench/records.h"

#include <fmt/format.h>

#include "common/error.h"

namespace darkslam::bench {

namespace {

using Json = nlohmann::ordered_json;

template <typename T>
Json opt(const std::optional<T>& v) {
  return v ? Json(*v) : Json(nullptr);
}

template <typename T>
std::optional<T> get_opt(const nlohmann::json& j, const char* key) {
  const auto it = j.find(key);
  if (it == j.end() || it->is_null()) return std::nullopt;
  return it->get<T>();
}

template <typename T>
T get(const nlohmann::json& j, const char* key) {
  const auto it = j.find(key);
  if (it == j.end()) fail("result record without \"{}\"", key);
  try {
    return it->get<T>();
  } catch (const nlohmann::json::exception& e) {
    fail("result record: \"{}\" has the wrong type ({})", key, e.what());
  }
}

std::string csv_field(const std::string& s) {
  if (s.find_first_of(",\"\n\r") == std::string::npos) return s;
  std::string out = "\"";
  for (char c : s) {
    if (c == '"') out += '"';
    out += c;
  }
  return out + "\"";
}

template <typename T>
std::string csv_num(const std::optional<T>& v) {
  if (!v) return "";
  if constexpr (std::is_floating_point_v<T>) return fmt::format("{:.6g}", *v);
  else return fmt::format("{}", *v);
}

}  // namespace

std::string to_string(RunStatus status) {
  switch (status) {
    case RunStatus::Ok: return "ok";
    case RunStatus::Failed: return "failed";
    case RunStatus::Crashed: return "crashed";
    case RunStatus::Timeout: return "timeout";
  }
  return "?";
}

RunStatus parse_run_status(const std::string& text) {
  for (RunStatus s : {RunStatus::Ok, RunStatus::Failed, RunStatus::Crashed, RunStatus::Timeout})
    if (to_string(s) == text) return s;
  fail("unknown run status '{}' (expected ok, failed, crashed or timeout)", text);
}

RunStatus run_status_of(const ChildResult& child) {
  switch (child.status) {
    case ChildStatus::Exited: return child.exit_code == 0 ? RunStatus::Ok : RunStatus::Failed;
    case ChildStatus::Signaled: return RunStatus::Crashed;
    case ChildStatus::TimedOut: return RunStatus::Timeout;
    case ChildStatus::Interrupted:
    case ChildStatus::SpawnFailed: return RunStatus::Failed;
  }
  return RunStatus::Failed;
}

nlohmann::ordered_json to_json(const RunRecord& r) {
  Json j;
  j["sequence"] = r.sequence;
  j["group"] = r.group;
  j["level"] = r.level;
  j["enhancer"] = r.enhancer;
  j["run"] = r.run;
  j["seed"] = r.seed;
  j["folder"] = r.folder.string();
  j["status"] = to_string(r.status);
  j["exit_code"] = opt(r.exit_code);
  j["signal"] = opt(r.signal);
  j["detail"] = r.detail;
  j["wall_s"] = r.wall_s;
  j["frames"] = opt(r.frames);
  j["frames_tracked"] = opt(r.frames_tracked);
  j["tracked_fraction"] = opt(r.tracked_fraction);
  j["init_time_s"] = opt(r.init_time_s);
  j["losses"] = opt(r.losses);
  j["maps"] = opt(r.maps);
  j["est_poses"] = r.est_poses;
  j["cr"] = opt(r.cr);
  j["cr_t"] = opt(r.cr_t);
  j["ate_rmse_m"] = opt(r.ate_rmse_m);
  j["c_ate_rmse_m"] = opt(r.c_ate_rmse_m);
  j["scale"] = opt(r.scale);
  j["ms_per_frame"] = {{"enhance", opt(r.ms.enhance)},
                       {"extract", opt(r.ms.extract)},
                       {"track", opt(r.ms.track)},
                       {"total", opt(r.ms.total)}};
  j["duration_s"] = opt(r.duration_s);
  j["untracked_end_s"] = opt(r.untracked_end_s);
  j["failure"] = r.failure;
  j["note"] = r.note;
  j["command"] = r.command;
  return j;
}

RunRecord run_record_from_json(const nlohmann::json& j) {
  if (!j.is_object()) fail("a result record must be a JSON object");
  RunRecord r;
  r.sequence = get<std::string>(j, "sequence");
  r.group = get<std::string>(j, "group");
  r.level = get<std::string>(j, "level");
  r.enhancer = get<std::string>(j, "enhancer");
  r.run = get<size_t>(j, "run");
  r.seed = get<uint64_t>(j, "seed");
  r.folder = get<std::string>(j, "folder");
  r.status = parse_run_status(get<std::string>(j, "status"));
  r.exit_code = get_opt<int>(j, "exit_code");
  r.signal = get_opt<int>(j, "signal");
  r.detail = get<std::string>(j, "detail");
  r.wall_s = get<double>(j, "wall_s");
  r.frames = get_opt<size_t>(j, "frames");
  r.frames_tracked = get_opt<size_t>(j, "frames_tracked");
  r.tracked_fraction = get_opt<double>(j, "tracked_fraction");
  r.init_time_s = get_opt<double>(j, "init_time_s");
  r.losses = get_opt<size_t>(j, "losses");
  r.maps = get_opt<size_t>(j, "maps");
  r.est_poses = get<size_t>(j, "est_poses");
  r.cr = get_opt<double>(j, "cr");
  r.cr_t = get_opt<double>(j, "cr_t");
  r.ate_rmse_m = get_opt<double>(j, "ate_rmse_m");
  r.c_ate_rmse_m = get_opt<double>(j, "c_ate_rmse_m");
  r.scale = get_opt<double>(j, "scale");
  const auto ms = get<nlohmann::json>(j, "ms_per_frame");
  r.ms.enhance = get_opt<double>(ms, "enhance");
  r.ms.extract = get_opt<double>(ms, "extract");
  r.ms.track = get_opt<double>(ms, "track");
  r.ms.total = get_opt<double>(ms, "total");
  r.duration_s = get_opt<double>(j, "duration_s");
  r.untracked_end_s = get_opt<double>(j, "untracked_end_s");
  r.failure = get_opt<std::string>(j, "failure").value_or("");
  r.note = get<std::string>(j, "note");
  r.command = get<std::vector<std::string>>(j, "command");
  return r;
}

nlohmann::ordered_json to_json(const MatchRecord& r) {
  Json j;
  j["sequence"] = r.sequence;
  j["enhancer"] = r.enhancer;
  j["folder"] = r.folder.string();
  j["status"] = to_string(r.status);
  j["detail"] = r.detail;
  j["wall_s"] = r.wall_s;
  j["extractor"] = r.extractor;
  j["step"] = r.step;
  j["pairs"] = r.pairs;
  j["mean_inliers"] = opt(r.mean_inliers);
  j["mean_matches"] = opt(r.mean_matches);
  j["mean_keypoints"] = opt(r.mean_keypoints);
  j["command"] = r.command;
  return j;
}

MatchRecord match_record_from_json(const nlohmann::json& j) {
  if (!j.is_object()) fail("a matching record must be a JSON object");
  MatchRecord r;
  r.sequence = get<std::string>(j, "sequence");
  r.enhancer = get<std::string>(j, "enhancer");
  r.folder = get<std::string>(j, "folder");
  r.status = parse_run_status(get<std::string>(j, "status"));
  r.detail = get<std::string>(j, "detail");
  r.wall_s = get<double>(j, "wall_s");
  r.extractor = get<std::string>(j, "extractor");
  r.step = get<size_t>(j, "step");
  r.pairs = get<size_t>(j, "pairs");
  r.mean_inliers = get_opt<double>(j, "mean_inliers");
  r.mean_matches = get_opt<double>(j, "mean_matches");
  r.mean_keypoints = get_opt<double>(j, "mean_keypoints");
  r.command = get<std::vector<std::string>>(j, "command");
  return r;
}

const std::vector<std::string>& failure_classes() {
  static const std::vector<std::string> classes = {"run failed", "crashed", "timed out", "never initialized",
                                                   "lost for good", "lost, new map", "bad scale",
                                                   "tracked but inaccurate"};
  return classes;
}

std::string failure_class(const RunRecord& r) {
  switch (r.status) {
    case RunStatus::Failed: return "run failed";
    case RunStatus::Crashed: return "crashed";
    case RunStatus::Timeout: return "timed out";
    case RunStatus::Ok: break;
  }
  if (!r.cr || *r.cr >= kFailureCr) return "";
  const double duration = r.duration_s.value_or(0.0);
  if (!r.init_time_s || *r.init_time_s > 0.5 * duration) return "never initialized";
  if (!r.untracked_end_s || *r.untracked_end_s > 0.1 * duration) return "lost for good";
  if (r.maps && *r.maps > 1) return "lost, new map";
  if (r.scale && !(*r.scale > 0.0)) return "bad scale";
  return "tracked but inaccurate";
}

std::string runs_csv(const std::vector<RunRecord>& runs) {
  std::string out =
      "sequence,group,level,enhancer,run,seed,status,exit_code,signal,detail,wall_s,frames,frames_tracked,"
      "tracked_fraction,init_time_s,losses,maps,est_poses,cr,cr_t,ate_rmse_m,c_ate_rmse_m,scale,"
      "ms_enhance,ms_extract,ms_track,ms_total,failure,note,folder\n";
  for (const auto& r : runs) {
    out += fmt::format("{},{},{},{},{},{},{},{},{},{},{:.3f},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}\n",
                       csv_field(r.sequence), csv_field(r.group), csv_field(r.level), csv_field(r.enhancer), r.run,
                       r.seed, to_string(r.status), csv_num(r.exit_code), csv_num(r.signal), csv_field(r.detail),
                       r.wall_s, csv_num(r.frames), csv_num(r.frames_tracked), csv_num(r.tracked_fraction),
                       csv_num(r.init_time_s), csv_num(r.losses), csv_num(r.maps), r.est_poses, csv_num(r.cr),
                       csv_num(r.cr_t), csv_num(r.ate_rmse_m), csv_num(r.c_ate_rmse_m), csv_num(r.scale),
                       csv_num(r.ms.enhance), csv_num(r.ms.extract), csv_num(r.ms.track), csv_num(r.ms.total),
                       csv_field(r.failure), csv_field(r.note), csv_field(r.folder.string()));
  }
  return out;
}

std::string matches_csv(const std::vector<MatchRecord>& matches) {
  std::string out = "sequence,enhancer,status,detail,wall_s,extractor,step,pairs,mean_inliers,mean_matches,mean_keypoints,folder\n";
  for (const auto& m : matches) {
    out += fmt::format("{},{},{},{},{:.3f},{},{},{},{},{},{},{}\n", csv_field(m.sequence), csv_field(m.enhancer),
                       to_string(m.status), csv_field(m.detail), m.wall_s, csv_field(m.extractor), m.step, m.pairs,
                       csv_num(m.mean_inliers), csv_num(m.mean_matches), csv_num(m.mean_keypoints),
                       csv_field(m.folder.string()));
  }
  return out;
}

}  // namespace darkslam::bench
