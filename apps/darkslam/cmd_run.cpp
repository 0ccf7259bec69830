// darkslam run: the whole pipeline on a dataset — enhancement, ORB extraction, tracking, local
// mapping and loop closing — writing a per-frame trajectory, the state of every frame, the
// keyframes and a summary with per-stage timing.
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>
#include <thread>

#include "command.h"
#include "common/error.h"
#include "common/interrupt.h"
#include "common/lookahead.h"
#include "common/progress.h"
#include "common/stats.h"
#include "common/timer.h"
#include "enhance/enhancer.h"
#include "enhance/light.h"
#include "io/atomic_file.h"
#include "io/dataset.h"
#include "io/settings.h"
#include "io/state_log.h"
#include "io/trajectory.h"
#include "map/map_io.h"
#include "slam/system.h"

namespace fs = std::filesystem;

namespace darkslam::app {
namespace {

struct RunArgs {
  std::string dataset;
  std::string config;
  std::string enhancer = "auto";
  std::string models;
  std::string out;
  bool realtime = false;
  uint64_t seed = 0;
  double fps = 0;
  std::string camera_size;  // WxH for camera:N
  size_t max_frames = 0;
  bool no_thread = false;
  bool no_loop_closing = false;
  bool lookahead = false;
  bool quiet = false;
  size_t start_frame = 0;
  std::string save_map;
  std::string load_map;
  bool localize_only = false;
  std::vector<std::string> blackout;  // "START:SECONDS" from the first frame
};

// A span of frames replaced by black images, as when the lights go out: the robustness test of
// relocalization. Seconds from the first frame's timestamp.
struct Blackout {
  double start_s = 0;
  double end_s = 0;
};

// "START:SECONDS" -> Blackout; an empty string when valid, else what is wrong (CLI11 validator).
std::string parse_blackout(const std::string& text, Blackout* out) {
  const auto colon = text.find(':');
  double start = 0, duration = 0;
  try {
    if (colon == std::string::npos) throw std::invalid_argument(text);
    size_t n1 = 0, n2 = 0;
    start = std::stod(text.substr(0, colon), &n1);
    duration = std::stod(text.substr(colon + 1), &n2);
    if (n1 != colon || n2 != text.size() - colon - 1) throw std::invalid_argument(text);
  } catch (const std::exception&) {
    return fmt::format("--blackout expects START:SECONDS (two numbers, e.g. 8:2), got '{}'", text);
  }
  if (!(start >= 0) || !(duration > 0)) return fmt::format("--blackout {}: START must be >= 0 and SECONDS > 0", text);
  if (out) *out = {start, start + duration};
  return {};
}

// "WxH" -> size; an empty string when valid, else what is wrong (CLI11 validator).
std::string parse_size(const std::string& text, cv::Size* out) {
  int w = 0, h = 0;
  char x = 0, rest = 0;
  if (std::sscanf(text.c_str(), "%d%c%d%c", &w, &x, &h, &rest) != 3 || x != 'x' || w <= 0 || h <= 0) {
    return fmt::format("--camera-size expects WxH (two positive integers, e.g. 640x480), got '{}'", text);
  }
  if (out) *out = cv::Size(w, h);
  return {};
}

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
  nlohmann::json j = {{"start_s", b.start_s}, {"end_s", b.end_s}};
  j["map_before"] = map_before ? nlohmann::json(*map_before) : nlohmann::json(nullptr);
  j["frames_to_resume"] = frames_to_resume ? nlohmann::json(*frames_to_resume) : nlohmann::json(nullptr);
  j["map_after"] = map_after ? nlohmann::json(*map_after) : nlohmann::json(nullptr);
  j["same_map"] = map_before && map_after && *map_before == *map_after;
  return j;
}

// A frame read, enhanced and (once the system exists) extracted, ready to be tracked.
struct PreparedFrame {
  size_t index = 0;
  int64_t t_ns = 0;
  double due_s = 0;      // seconds after the first frame (its arrival with --realtime)
  double arrival_s = 0;  // wall clock (run start = 0) when it became available
  cv::Mat gray;          // enhanced
  enhance::FrameLight light;
  double enhance_ms = 0;
  slam::ExtractedFrame extracted;  // empty until the system exists
};

// What the front end saw and did on one frame (diagnostics.txt), so that a failed frame can
// be explained: its light, the gain and curve applied, the keypoints found, the inliers tracked.
struct FrameDiagnostics {
  int64_t t_ns = 0;
  io::TrackingState state = io::TrackingState::NotInitialized;
  enhance::FrameLight light;
  size_t keypoints = 0;
  int inliers = 0;
};

void write_diagnostics(const fs::path& file, const std::vector<FrameDiagnostics>& rows) {
  std::string text = "# timestamp state exposure_dn noise_dn gain gamma keypoints inliers\n";
  for (const auto& r : rows) {
    text += fmt::format("{:.6f} {} {:.3f} {:.3f} {:.3f} {:.3f} {} {}\n", static_cast<double>(r.t_ns) * 1e-9,
                        io::to_string(r.state), r.light.exposure_dn, r.light.noise_dn, r.light.gain, r.light.gamma,
                        r.keypoints, r.inliers);
  }
  io::write_text_atomic(file, text);
}

// The light of a frame whose enhancer did not measure it (every method but auto).
enhance::FrameLight measure_light(const cv::Mat& image) {
  cv::Mat gray = image;
  if (image.channels() == 3) cv::cvtColor(image, gray, cv::COLOR_BGR2GRAY);
  const enhance::LightEstimate e = enhance::estimate_light(gray, 4);
  enhance::FrameLight light;
  light.exposure_dn = e.mean_dn;
  light.noise_dn = e.noise_dn;
  return light;
}

nlohmann::json timing_json(const std::vector<double>& ms) {
  const Summary s = summarize(ms);
  return {{"median", s.median}, {"mean", s.mean}, {"p95", s.p95}, {"count", s.count}};
}

int run(const RunArgs& a) {
  io::DatasetOptions dopt;
  dopt.fps = a.fps;
  dopt.color = io::ColorMode::AsIs;
  if (!a.camera_size.empty()) parse_size(a.camera_size, &dopt.capture_size);  // validated by CLI11
  install_interrupt_handler();  // Ctrl-C ends the run with every output written
  auto dataset = io::open_dataset(a.dataset, dopt);
  const bool live = dataset->kind() == io::DatasetKind::Live;
  std::vector<Blackout> blackouts(a.blackout.size());
  for (size_t i = 0; i < a.blackout.size(); ++i) parse_blackout(a.blackout[i], &blackouts[i]);  // validated by CLI11
  size_t n_blacked_out = 0;

  io::Settings settings;
  if (!a.config.empty()) {
    settings = io::Settings::load(a.config);
  } else if (dataset->settings_file()) {
    settings = io::Settings::load(*dataset->settings_file());
    spdlog::info("settings: {} (the dataset's own; --config overrides it)", dataset->settings_file()->string());
  }
  std::optional<io::CameraParams> cam = settings.camera();
  if (!cam) cam = dataset->camera();
  if (!cam) {
    fail("no camera intrinsics: give --config SETTINGS.yaml with Camera.fx/fy/cx/cy (ORB-SLAM2 keys); dataset {} "
         "carries none",
         a.dataset);
  }
  slam::SlamOptions options = slam::SlamOptions::from(settings);
  if (!settings.has("Camera.fps") && cam->fps > 0) options.frame_rate_hz = cam->fps;
  options.seed = a.seed;
  if (a.no_thread) options.local_mapping_thread = false;
  if (a.no_loop_closing) options.loop_closing = false;
  // A live camera paces itself; offline runs wait for mapping as a camera's frames would.
  if (a.realtime || live) options.pace_while_mapping = false;

  enhance::EnhancerOptions eopt;
  eopt.models_dir = a.models;
  auto enhancer = enhance::make_enhancer(a.enhancer, eopt);

  const fs::path out_dir(a.out);
  io::ensure_directory(out_dir);

  std::unique_ptr<slam::System> system;
  geometry::PinholeCamera camera;
  spdlog::info("dataset {} ({}, {} frames), enhancer {}", dataset->root().string(), io::to_string(dataset->kind()),
               dataset->size(), enhancer->spec());

  std::vector<io::FrameStateRecord> states;
  std::vector<FrameDiagnostics> diagnostics;
  std::vector<double> t_enhance, t_extract, t_track, t_total, t_pace;
  size_t n_frames = 0, n_tracked = 0, n_dropped = 0;
  std::optional<int64_t> first_t_ns, init_t_ns;
  std::string last_note;
  // Saved and loaded maps (map/map_io.h).
  std::optional<map::MapFileInfo> loaded;
  size_t n_localized = 0;  // OK frames in the loaded map
  double load_ms = 0;
  if (a.start_frame > 0) {
    if (auto* list = dynamic_cast<io::ImageListDataset*>(dataset.get())) {
      list->seek(a.start_frame);
    } else {
      for (size_t i = 0; i < a.start_frame && dataset->next(); ++i) {
      }
    }
  }
  const size_t available = dataset->size() > a.start_frame ? dataset->size() - a.start_frame : 0;
  Progress progress("run", a.max_frames ? std::min(a.max_frames, available) : available, !a.quiet);
  Stopwatch wall;
  std::vector<double> t_latency;

  // Reads the next frame to run on (nullopt at the end), blacks it out if asked, enhances it and,
  // once the system exists, extracts its features for the extractor given. In the look-ahead
  // this runs on the worker thread while the previous frame is tracked: it touches only the
  // dataset, the enhancer, the blackout count and the extractors.
  auto prepare = [&](std::optional<bool> extract_for_init) -> std::optional<PreparedFrame> {
    double arrival_s = wall.elapsed_s();
    if (interrupted()) return std::nullopt;
    auto frame = dataset->next();
    if (live) arrival_s = wall.elapsed_s();  // next() waited for the camera
    if (!frame || (a.max_frames && frame->index >= a.start_frame + a.max_frames)) return std::nullopt;
    if (!first_t_ns) first_t_ns = frame->t_ns;
    PreparedFrame p;
    p.index = frame->index;
    p.t_ns = frame->t_ns;
    p.due_s = static_cast<double>(frame->t_ns - *first_t_ns) * 1e-9;
    if (a.realtime && wall.elapsed_s() < p.due_s) {
      // Frames arrive at their timestamps.
      std::this_thread::sleep_for(std::chrono::duration<double>(p.due_s - wall.elapsed_s()));
    }
    p.arrival_s = a.realtime ? std::max(arrival_s, p.due_s) : arrival_s;
    if (std::any_of(blackouts.begin(), blackouts.end(), [&](const Blackout& b) { return p.due_s >= b.start_s && p.due_s < b.end_s; })) {
      frame->image = cv::Mat::zeros(frame->image.size(), frame->image.type());
      ++n_blacked_out;
    }
    Stopwatch clock;
    enhance::EnhanceOutput enhanced;
    enhancer->apply_at(frame->image, frame->t_ns, enhanced);
    p.enhance_ms = clock.elapsed_ms();
    p.gray = enhanced.gray;
    p.light = std::isnan(enhanced.light.exposure_dn) ? measure_light(frame->image) : enhanced.light;
    if (extract_for_init) p.extracted = system->extract(p.gray, p.index, *extract_for_init);
    return p;
  };

  auto first = prepare(std::nullopt);
  if (!first) fail("dataset {} has no frames to run on", a.dataset);
  {
    const cv::Mat& gray = first->gray;
    if (cam->width == 0 || cam->height == 0) cam->width = gray.cols, cam->height = gray.rows;
    if (cam->width != gray.cols || cam->height != gray.rows) {
      fail("images are {}x{} but the camera is {}x{} (Camera.width/height)", gray.cols, gray.rows, cam->width,
           cam->height);
    }
    camera = geometry::PinholeCamera(*cam);
    options.extractor.fit_to_image(gray.size(), settings);
    // With the look-ahead, extraction has a thread of its own beside tracking: its levels run one
    // after the other there rather than competing for the cores with tracking and mapping.
    if (a.lookahead) options.extractor.parallel = false;
    spdlog::info("{}", io::describe(*cam));
    spdlog::info("{}", options.describe());
    system = std::make_unique<slam::System>(camera, options);
    if (!a.load_map.empty()) {
      Stopwatch load_clock;
      loaded = system->load_map(a.load_map, a.localize_only);
      load_ms = load_clock.elapsed_ms();
      spdlog::info("loaded map {}: {} keyframes, {} points, {} bytes in {:.0f} ms{}", a.load_map, loaded->keyframes,
                   loaded->points, loaded->bytes, load_ms, a.localize_only ? " (localization only)" : "");
    }
  }
  // The look-ahead: frame k+1 is read, enhanced and extracted (for the extractor that tracking
  // needs now) while frame k is tracked; when frame k changed what the next frame needs (the
  // tracker initialized or lost its map), frame k+1 is extracted again before it is tracked, so
  // the results are those of running the stages one after the other.
  std::optional<Lookahead<std::optional<PreparedFrame>>> lookahead;
  if (a.lookahead) lookahead.emplace();
  const double period_s = 1.0 / (options.frame_rate_hz > 0 ? options.frame_rate_hz : 30.0);
  std::optional<PreparedFrame> current = std::move(first);
  size_t n_extracted_again = 0;  // look-ahead extractions for the extractor the frame turned out not to need
  while (current) {
    PreparedFrame& f = *current;
    if (a.realtime && wall.elapsed_s() > f.due_s + period_s) {
      // Already older than the next frame's arrival when the tracker became free: dropped, as a
      // robot's camera driver would.
      ++n_dropped;
      current = lookahead ? (lookahead->start([&] { return prepare(system->initializing()); }), lookahead->get())
                          : prepare(system->initializing());
      continue;
    }
    const bool for_init = system->initializing();
    if (!f.extracted.features || f.extracted.for_initialization != for_init) {
      n_extracted_again += f.extracted.features != nullptr;
      f.extracted = system->extract(f.gray, f.index, for_init);
    }
    if (lookahead) lookahead->start([&prepare, for_init] { return prepare(for_init); });
    const double extract_ms = f.extracted.extract_ms;
    const slam::FrameResult r = system->process(f.gray, f.t_ns, f.index, std::move(f.extracted));
    t_latency.push_back(1000.0 * (wall.elapsed_s() - f.arrival_s) - r.pace_ms - (n_frames == 0 ? load_ms : 0.0));
    t_enhance.push_back(f.enhance_ms);
    t_extract.push_back(extract_ms);
    t_track.push_back(r.track_ms);
    t_pace.push_back(r.pace_ms);
    // The work of the frame's stages; the map load and the offline pacing wait are not frame time.
    t_total.push_back(f.enhance_ms + extract_ms + r.track_ms);
    ++n_frames;
    states.push_back({f.t_ns, r.outcome.state, r.outcome.map_id});
    diagnostics.push_back({f.t_ns, r.outcome.state, f.light, r.n_keypoints, r.outcome.inliers});
    if (r.T_w_c) {
      ++n_tracked;
      n_localized += loaded && r.outcome.map_id == 0;
      if (!init_t_ns) init_t_ns = f.t_ns;
    }
    if (!r.outcome.note.empty() && r.outcome.note != last_note) {
      spdlog::debug("frame {}: {}", f.index, r.outcome.note);
      last_note = r.outcome.note;
    }
    const auto m = system->current_map();
    progress.update(n_frames, fmt::format("{} | tracked {} | map {}: {} kf, {} pts", io::to_string(r.outcome.state),
                                          n_tracked, m.map_id, m.keyframes, m.points));
    current = lookahead ? lookahead->get() : prepare(system->initializing());
  }
  const double run_s = wall.elapsed_s();
  progress.finish();
  if (interrupted()) spdlog::info("stopped by a signal (Ctrl-C) after {} frames: writing the outputs", n_frames);
  n_dropped += dataset->frames_dropped();
  const std::string dataset_root = dataset->root().string();
  dataset.reset();  // a live source stops reading before the final bundle adjustment
  system->finish();
  std::optional<size_t> saved_bytes;
  double save_ms = 0;
  if (!a.save_map.empty()) {
    Stopwatch save_clock;
    saved_bytes = system->save_map(a.save_map);
    save_ms = save_clock.elapsed_ms();
    if (system->current_map().keyframes == 0) {
      spdlog::warn("saved map {} is empty: the current map {} has no keyframes (tracking lost the previous map and "
                   "has not initialized a new one)",
                   a.save_map, system->current_map().map_id);
    }
  }

  // Poses recomposed from their reference keyframes now: loop closures after a frame count. One
  // map per file (maps do not share a frame): the map that tracked the most frames in
  // trajectory.txt and keyframes.txt, any other in trajectory_map<id>.txt and keyframes_map<id>.txt.
  const int trajectory_map = system->trajectory_map();
  io::write_trajectory(out_dir / "trajectory.txt", system->frame_trajectory(), io::TrajectoryFormat::Tum);
  io::write_state_log(out_dir / "states.txt", states);
  write_diagnostics(out_dir / "diagnostics.txt", diagnostics);
  io::write_trajectory(out_dir / "keyframes.txt", system->keyframe_trajectory(), io::TrajectoryFormat::Tum);
  nlohmann::json other_maps = nlohmann::json::array();
  for (const int id : system->maps_with_frames()) {
    if (id == trajectory_map) continue;
    const auto frames = system->frame_trajectory(id);
    io::write_trajectory(out_dir / fmt::format("trajectory_map{}.txt", id), frames, io::TrajectoryFormat::Tum);
    io::write_trajectory(out_dir / fmt::format("keyframes_map{}.txt", id), system->keyframe_trajectory(id),
                         io::TrajectoryFormat::Tum);
    other_maps.push_back({{"map", id}, {"frames", frames.size()}});
  }

  const auto m = system->current_map();
  const auto ms = system->mapping_stats();
  const auto ls = system->loop_stats();
  nlohmann::json j;
  j["dataset"] = dataset_root;
  j["enhancer"] = enhancer->spec();
  j["seed"] = a.seed;
  j["realtime"] = a.realtime;
  j["live"] = live;
  j["interrupted"] = interrupted();
  j["frames"] = n_frames;
  j["frames_dropped"] = n_dropped;
  j["frames_tracked"] = n_tracked;
  j["lookahead"] = {{"enabled", a.lookahead}, {"frames_extracted_again", n_extracted_again}};
  j["throughput_fps"] = run_s > 0 ? static_cast<double>(n_frames) / run_s : 0.0;
  j["tracked_fraction"] = static_cast<double>(n_tracked) / static_cast<double>(n_frames);
  j["time_to_initialize_s"] = init_t_ns ? nlohmann::json(static_cast<double>(*init_t_ns - *first_t_ns) * 1e-9)
                                        : nlohmann::json(nullptr);
  j["maps"] = system->n_maps();
  j["trajectory_map"] = trajectory_map >= 0 ? nlohmann::json(trajectory_map) : nlohmann::json(nullptr);
  j["other_map_trajectories"] = other_maps;
  j["keyframes"] = m.keyframes;
  j["map_points"] = m.points;
  j["timing_ms"] = {{"enhance", timing_json(t_enhance)},
                    {"extract", timing_json(t_extract)},
                    {"track", timing_json(t_track)},
                    {"total", timing_json(t_total)},
                    {"latency", timing_json(t_latency)},
                    {"pace_wait", timing_json(t_pace)},
                    {"local_ba", timing_json(ms.local_ba_ms)},
                    {"loop_detection", timing_json(ls.detect_ms)},
                    {"loop_correction", timing_json(ls.correct_ms)},
                    {"essential_graph", timing_json(ls.essential_graph_ms)},
                    {"global_ba", timing_json(ls.global_ba_ms)},
                    {"map_merge", timing_json(ls.merge_ms)}};
  nlohmann::json loops = nlohmann::json::array();
  for (const auto& e : ls.loops) {
    loops.push_back({{"keyframe", e.keyframe_id},
                     {"frame", e.frame_index},
                     {"loop_keyframe", e.loop_keyframe_id},
                     {"loop_frame", e.loop_frame_index},
                     {"sim3_inliers", e.sim3_inliers},
                     {"matches", e.matches},
                     {"scale", e.scale}});
  }
  j["loop_closures"] = ls.loops.size();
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
  j["map_merges"] = ls.merges.size();
  j["loop_closing"] = {{"enabled", system->loop_closing_enabled()},
                       {"loops", loops},
                       {"merges", merges},
                       {"global_ba_completed", ls.global_ba_completed},
                       {"global_ba_aborted", ls.global_ba_aborted}};
  const auto& fba = system->final_ba_stats();
  j["final_bundle_adjustment"] = {
      {"maps", fba.maps}, {"keyframes", fba.keyframes}, {"points", fba.points}, {"ms", fba.ms}};
  if (!blackouts.empty()) {
    j["frames_blacked_out"] = n_blacked_out;
    j["blackouts"] = nlohmann::json::array();
    for (const auto& b : blackouts) j["blackouts"].push_back(blackout_recovery(b, states, *first_t_ns));
  }
  j["mapping"] = {{"keyframes_processed", ms.keyframes_processed},
                  {"points_created", ms.points_created},
                  {"points_culled", ms.points_culled},
                  {"keyframes_culled", ms.keyframes_culled}};
  j["start_frame"] = a.start_frame;
  if (loaded) {
    j["loaded_map"] = {{"file", a.load_map},
                       {"localize_only", a.localize_only},
                       {"keyframes", loaded->keyframes},
                       {"points", loaded->points},
                       {"bytes", loaded->bytes},
                       {"load_ms", load_ms},
                       {"saved_map_id", loaded->map_id},
                       {"frames_localized", n_localized},
                       {"localized_fraction", static_cast<double>(n_localized) / static_cast<double>(n_frames)}};
  }
  if (saved_bytes) {
    j["saved_map"] = {{"file", a.save_map}, {"map_id", m.map_id}, {"keyframes", m.keyframes},
                      {"points", m.points}, {"bytes", *saved_bytes}, {"save_ms", save_ms}};
  }
  io::write_text_atomic(out_dir / "summary.json", j.dump(2) + "\n");

  const Summary total = summarize(t_total);
  fmt::print("frames {}, tracked {} ({:.1f}%), maps {}, keyframes {}, map points {}, loops closed {}, maps merged {}\n",
             n_frames, n_tracked, 100.0 * static_cast<double>(n_tracked) / static_cast<double>(n_frames),
             system->n_maps(), m.keyframes, m.points, ls.loops.size(), ls.merges.size());
  if (!other_maps.empty()) {
    std::string others;
    for (const auto& o : other_maps) others += fmt::format(" trajectory_map{}.txt ({} frames)", o["map"].get<int>(), o["frames"].get<size_t>());
    fmt::print("trajectory.txt holds map {} (the map that tracked the most frames); other maps:{}\n", trajectory_map, others);
  }
  fmt::print("ms per frame (median): enhance {:.2f}, extract {:.2f}, track {:.2f}, total {:.2f}; latency {:.2f}, "
             "{:.1f} frames/s{}\n",
             summarize(t_enhance).median, summarize(t_extract).median, summarize(t_track).median, total.median,
             summarize(t_latency).median, j["throughput_fps"].get<double>(), a.lookahead ? " (look-ahead)" : "");
  if (loaded) {
    fmt::print("loaded map {} ({} keyframes, {} points) in {:.0f} ms; {} frames localized in it ({:.1f}%)\n",
               a.load_map, loaded->keyframes, loaded->points, load_ms, n_localized,
               100.0 * static_cast<double>(n_localized) / static_cast<double>(n_frames));
  }
  if (saved_bytes) {
    fmt::print("saved map {} ({} keyframes, {} points, {} bytes) in {:.0f} ms\n", a.save_map, m.keyframes, m.points,
               *saved_bytes, save_ms);
  }
  if (j.contains("blackouts")) {
    for (const auto& b : j["blackouts"]) {
      fmt::print("blackout {:.2f}-{:.2f} s: {}\n", b["start_s"].get<double>(), b["end_s"].get<double>(),
                 b["frames_to_resume"].is_null()
                     ? std::string("tracking did not resume")
                     : fmt::format("tracking resumed {} frames after the light returned, {}", b["frames_to_resume"].get<size_t>(),
                                   b["same_map"].get<bool>() ? "in the same map" : "in another map"));
    }
  }
  fmt::print("wrote {}/trajectory.txt, states.txt, diagnostics.txt, keyframes.txt, summary.json\n", out_dir.string());
  return 0;
}

RunFn setup(CLI::App& sub) {
  auto a = std::make_shared<RunArgs>();
  sub.add_option("--dataset", a->dataset,
                 "Input sequence: tum:PATH, euroc:PATH, kitti:PATH, folder:PATH, video:FILE or PATH; or a live "
                 "source: camera:N (V4L2 device N or a /dev/video path) or gst:PIPELINE (GStreamer, ending in "
                 "appsink). Live frames are stamped at arrival, the newest is always taken (the others count as "
                 "dropped), and Ctrl-C ends the run with every output written")
      ->required();
  sub.add_option("--config", a->config,
                 "Settings YAML (ORB-SLAM2 keys Camera.*, ORBextractor.*; our DarkSLAM.* keys). Default: the "
                 "dataset's camera.yaml (TUM layout), read as settings; for EuRoC and KITTI their intrinsics. "
                 "Extractor values that no file sets follow the image size");
  sub.add_option("--enhancer", a->enhancer, "Low-light enhancement spec (see `darkslam enhance --list`)")
      ->capture_default_str();
  sub.add_option("--models", a->models, "Folder of learned enhancer weights (default: $DARKSLAM_MODELS, ../shared/models)");
  sub.add_option("--out", a->out,
                 "Output folder: trajectory.txt, states.txt, diagnostics.txt (per frame: light, gain, keypoints, "
                 "inliers), keyframes.txt, summary.json")
      ->required();
  sub.add_flag("--realtime", a->realtime,
               "Pace input to the timestamps and drop frames the tracker cannot keep up with");
  sub.add_option("--seed", a->seed, "Seed for RANSAC sampling")->capture_default_str();
  sub.add_option("--fps", a->fps, "Frame rate for image folders (and to override video timestamps; the rate "
                                  "asked of a camera:N)");
  sub.add_option("--camera-size", a->camera_size, "WxH asked of a camera:N (default: the device's)")
      ->check(CLI::Validator([](std::string& v) { return parse_size(v, nullptr); }, "WxH"));
  sub.add_option("--start-frame", a->start_frame,
                 "Begin at this frame of the dataset (0-based; earlier frames are skipped, frame numbers and "
                 "timestamps stay the dataset's)")
      ->capture_default_str();
  sub.add_option("--max-frames", a->max_frames, "Stop after this many frames from the start frame (0: all)")
      ->capture_default_str();
  sub.add_option("--save-map", a->save_map,
                 "After the run, save the map to FILE (a versioned binary file, see README); when tracking "
                 "started several maps, the current (last) one is saved");
  auto* load = sub.add_option("--load-map", a->load_map,
                              "Start in the map saved in FILE: tracking begins LOST and relocalizes in it; the "
                              "trajectory is in that map's frame. The camera and the vocabulary must be the ones "
                              "the map was built with. Without --localize-only the map is extended as usual");
  sub.add_flag("--localize-only", a->localize_only,
               "With --load-map: only localize in the loaded map (no new keyframes, no local mapping, no new "
               "maps; a lost frame keeps relocalizing)")
      ->needs(load);
  sub.add_flag("--no-mapping-thread", a->no_thread,
               "Run local mapping and loop closing inline after each keyframe (slower, deterministic for a given seed)");
  sub.add_flag("--lookahead", a->lookahead,
               "Read, enhance and extract the next frame on a thread of its own while this one is tracked (the "
               "results are those of the sequential run; faster only where a core is free: see docs/benchmarks.md)");
  sub.add_flag("--no-loop-closing", a->no_loop_closing,
               "Do not close loops (same as DarkSLAM.loopClosing: 0; loops are closed by default when a vocabulary "
               "is loaded)");
  sub.add_option("--blackout", a->blackout,
                 "START:SECONDS — replace the frames from START to START+SECONDS (seconds after the first frame) "
                 "by black images, to test relocalization; repeatable. summary.json then reports, per blackout, the "
                 "frames until tracking resumed and whether in the same map")
      ->check(CLI::Validator([](std::string& v) { return parse_blackout(v, nullptr); }, "START:SECONDS"));
  sub.add_flag("-q,--quiet", a->quiet, "No progress line");
  return [a] { return run(*a); };
}

Registration reg{"run", "Run monocular SLAM with low-light enhancement on a dataset", setup};

}  // namespace
}  // namespace darkslam::app
