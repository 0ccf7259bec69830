#include "pipeline/recorder.h"

#include <fmt/format.h>

#include "common/stats.h"
#include "io/atomic_file.h"
#include "io/trajectory.h"

namespace fs = std::filesystem;

namespace darkslam::pipeline {
namespace {

nlohmann::json timing_json(const std::vector<double>& ms) {
  const Summary s = summarize(ms);
  return {{"median", s.median}, {"mean", s.mean}, {"p95", s.p95}, {"max", s.max}, {"count", s.count}};
}

nlohmann::json null_or(const auto& value) { return value ? nlohmann::json(*value) : nlohmann::json(nullptr); }

// How tracking came back after a blackout: frames after the light returned until the first
// tracked frame, and whether that frame is in the map tracked before the blackout.
nlohmann::json blackout_recovery(const Blackout& b, const std::vector<io::FrameStateRecord>& states, int64_t t0_ns) {
  auto rel_s = [&](int64_t t_ns) { return static_cast<double>(t_ns - t0_ns) * 1e-9; };
  std::optional<int> map_before, map_after;
  std::optional<size_t> frames_to_resume;
  size_t after = 0;
  for (const auto& st : states) {
    const double t = rel_s(st.t_ns);
    if (t < b.start_s) {
      if (st.state == io::TrackingState::Ok) map_before = st.map_id;
    } else if (t >= b.end_s) {
      if (st.state == io::TrackingState::Ok) {
        frames_to_resume = after;
        map_after = st.map_id;
        break;
      }
      ++after;
    }
  }
  return {{"start_s", b.start_s},
          {"end_s", b.end_s},
          {"map_before", null_or(map_before)},
          {"frames_to_resume", null_or(frames_to_resume)},
          {"map_after", null_or(map_after)},
          {"same_map", map_before && map_after && *map_before == *map_after}};
}

nlohmann::json loop_closing_json(const slam::System& system) {
  const auto ls = system.loop_stats();
  auto loop_json = [](const slam::LoopClosureEvent& e) {
    return nlohmann::json{{"keyframe", e.keyframe_id},       {"frame", e.frame_index},
                          {"loop_keyframe", e.loop_keyframe_id}, {"loop_frame", e.loop_frame_index},
                          {"sim3_inliers", e.sim3_inliers},  {"matches", e.matches},
                          {"scale", e.scale},                {"rotation_deg", e.rotation_deg},
                          {"turned_deg", e.turned_deg}};
  };
  nlohmann::json loops = nlohmann::json::array(), refused = nlohmann::json::array();
  for (const auto& e : ls.loops) loops.push_back(loop_json(e));
  for (const auto& e : ls.refused) refused.push_back(loop_json(e));
  nlohmann::json merges = nlohmann::json::array();
  for (const auto& e : ls.merges) {
    merges.push_back({{"map", e.from_map},
                      {"into_map", e.into_map},
                      {"keyframe", e.keyframe_id},
                      {"frame", e.frame_index},
                      {"match_keyframe", e.match_keyframe_id},
                      {"match_frame", e.match_frame_index},
                      {"sim3_inliers", e.sim3_inliers},
                      {"matches", e.matches},
                      {"scale", e.scale},
                      {"keyframes_moved", e.moved.keyframes},
                      {"points_moved", e.moved.points},
                      {"points_fused", e.fused}});
  }
  return {{"enabled", system.loop_closing_enabled()},
          {"loops", loops},
          {"refused", refused},
          {"merges", merges},
          {"global_ba_completed", ls.global_ba_completed},
          {"global_ba_aborted", ls.global_ba_aborted}};
}

}  // namespace

void Recorder::add(const PreparedFrame& f, const slam::FrameResult& r, const FrameTimes& times, bool in_loaded_map) {
  t_read_.push_back(times.read);
  t_enhance_.push_back(times.enhance);
  t_extract_.push_back(times.extract);
  t_track_.push_back(times.track);
  t_pace_.push_back(times.pace_wait);
  t_latency_.push_back(times.latency);
  // The work of the frame's stages; the map load and the pacing wait are not frame time.
  t_total_.push_back(times.enhance + times.extract + times.track);
  states_.push_back({f.t_ns, r.outcome.state, r.outcome.map_id});
  diagnostics_.push_back({f.t_ns, r.outcome.state, f.light, r.n_keypoints, r.outcome.inliers});
  if (!first_t_ns_) first_t_ns_ = f.t_ns;
  if (r.T_w_c) {
    ++tracked_;
    localized_ += in_loaded_map;
    if (!init_t_ns_) init_t_ns_ = f.t_ns;
  }
}

void Recorder::write_diagnostics(const fs::path& file) const {
  std::string text = "# timestamp state exposure_dn noise_dn gain gamma keypoints inliers\n";
  for (const auto& r : diagnostics_) {
    text += fmt::format("{:.6f} {} {:.3f} {:.3f} {:.3f} {:.3f} {} {}\n", static_cast<double>(r.t_ns) * 1e-9,
                        io::to_string(r.state), r.light.exposure_dn, r.light.noise_dn, r.light.gain, r.light.gamma,
                        r.keypoints, r.inliers);
  }
  io::write_text_atomic(file, text);
}

nlohmann::json Recorder::frame_timings() const {
  return {{"read", timing_json(t_read_)},       {"enhance", timing_json(t_enhance_)}, {"extract", timing_json(t_extract_)},
          {"track", timing_json(t_track_)},     {"total", timing_json(t_total_)},
          {"latency", timing_json(t_latency_)}, {"pace_wait", timing_json(t_pace_)}};
}

nlohmann::json Recorder::write(const fs::path& out_dir, const Frontend& frontend, const RunInfo& info) const {
  // Poses recomposed from their reference keyframes now: loop closures after a frame count. One
  // map per file (maps do not share a frame): the map that tracked the most frames in
  // trajectory.txt and keyframes.txt, any other in trajectory_map<id>.txt and keyframes_map<id>.txt.
  const slam::System& system = frontend.system();
  const int trajectory_map = system.trajectory_map();
  io::write_trajectory(out_dir / "trajectory.txt", system.frame_trajectory(), io::TrajectoryFormat::Tum);
  io::write_state_log(out_dir / "states.txt", states_);
  write_diagnostics(out_dir / "diagnostics.txt");
  io::write_trajectory(out_dir / "keyframes.txt", system.keyframe_trajectory(), io::TrajectoryFormat::Tum);
  nlohmann::json other_maps = nlohmann::json::array();
  for (const int id : system.maps_with_frames()) {
    if (id == trajectory_map) continue;
    const auto frames = system.frame_trajectory(id);
    io::write_trajectory(out_dir / fmt::format("trajectory_map{}.txt", id), frames, io::TrajectoryFormat::Tum);
    io::write_trajectory(out_dir / fmt::format("keyframes_map{}.txt", id), system.keyframe_trajectory(id),
                         io::TrajectoryFormat::Tum);
    other_maps.push_back({{"map", id}, {"frames", frames.size()}});
  }
  nlohmann::json j = summary(frontend, info, other_maps);
  io::write_text_atomic(out_dir / "summary.json", j.dump(2) + "\n");
  return j;
}

nlohmann::json Recorder::summary(const Frontend& frontend, const RunInfo& info, const nlohmann::json& other_maps) const {
  const slam::System& system = frontend.system();
  const int trajectory_map = system.trajectory_map();
  const auto m = system.current_map();
  const auto ms = system.mapping_stats();
  const auto ls = system.loop_stats();
  const double n_frames = static_cast<double>(frames());
  nlohmann::json j;
  j["dataset"] = info.dataset;
  j["enhancer"] = frontend.enhancer().spec();
  j["seed"] = info.seed;
  j["realtime"] = info.realtime;
  j["live"] = info.live;
  j["interrupted"] = info.interrupted;
  if (!info.failure.empty()) j["failure"] = info.failure;
  j["frames"] = frames();
  j["frames_dropped"] = info.frames_dropped;
  j["frames_tracked"] = tracked_;
  j["frames_before_initialization"] = frontend.system().frames_placed_before_initialization();
  j["lookahead"] = {{"enabled", info.lookahead}, {"frames_extracted_again", frontend.frames_extracted_again()}};
  j["throughput_fps"] = info.run_s > 0 ? n_frames / info.run_s : 0.0;
  j["tracked_fraction"] = static_cast<double>(tracked_) / n_frames;
  j["time_to_initialize_s"] =
      init_t_ns_ ? nlohmann::json(static_cast<double>(*init_t_ns_ - *first_t_ns_) * 1e-9) : nlohmann::json(nullptr);
  j["maps"] = system.n_maps();
  j["trajectory_map"] = trajectory_map >= 0 ? nlohmann::json(trajectory_map) : nlohmann::json(nullptr);
  j["other_map_trajectories"] = other_maps;
  j["keyframes"] = m.keyframes;
  j["map_points"] = m.points;
  j["timing_ms"] = frame_timings();
  j["timing_ms"]["local_ba"] = timing_json(ms.local_ba_ms);
  j["timing_ms"]["loop_detection"] = timing_json(ls.detect_ms);
  j["timing_ms"]["loop_closing_map_lock"] = timing_json(ls.lock_hold_ms);
  j["timing_ms"]["loop_correction"] = timing_json(ls.correct_ms);
  j["timing_ms"]["essential_graph"] = timing_json(ls.essential_graph_ms);
  j["timing_ms"]["global_ba"] = timing_json(ls.global_ba_ms);
  j["timing_ms"]["map_merge"] = timing_json(ls.merge_ms);
  j["loop_closures"] = ls.loops.size();
  j["map_merges"] = ls.merges.size();
  j["loop_closing"] = loop_closing_json(system);
  const auto& fba = system.final_ba_stats();
  j["final_bundle_adjustment"] = {
      {"maps", fba.maps}, {"keyframes", fba.keyframes}, {"points", fba.points}, {"ms", fba.ms}};
  if (!info.blackouts.empty()) {
    j["frames_blacked_out"] = info.frames_blacked_out;
    j["blackouts"] = nlohmann::json::array();
    for (const auto& b : info.blackouts) j["blackouts"].push_back(blackout_recovery(b, states_, *first_t_ns_));
  }
  j["mapping"] = {{"keyframes_processed", ms.keyframes_processed},
                  {"points_created", ms.points_created},
                  {"points_culled", ms.points_culled},
                  {"keyframes_culled", ms.keyframes_culled}};
  j["start_frame"] = info.start_frame;
  if (const auto& loaded = frontend.loaded_map()) {
    j["loaded_map"] = {{"file", info.load_map},
                       {"localize_only", info.localize_only},
                       {"keyframes", loaded->keyframes},
                       {"points", loaded->points},
                       {"bytes", loaded->bytes},
                       {"load_ms", frontend.load_ms()},
                       {"saved_map_id", loaded->map_id},
                       {"frames_localized", localized_},
                       {"localized_fraction", static_cast<double>(localized_) / n_frames}};
  }
  if (info.saved_bytes) {
    j["saved_map"] = {{"file", info.save_map}, {"map_id", m.map_id}, {"keyframes", m.keyframes},
                      {"points", m.points}, {"bytes", *info.saved_bytes}, {"save_ms", info.save_ms}};
  }
  return j;
}

}  // namespace darkslam::pipeline
