// darkslam run: the whole pipeline on a dataset — enhancement, ORB extraction, tracking, local
// mapping and loop closing — writing a per-frame trajectory, the state of every frame, the
// keyframes and a summary with per-stage timing. The CLI over pipeline::run (src/pipeline/).
#include <fmt/format.h>

#include <cstdio>
#include <nlohmann/json.hpp>

#include "command.h"
#include "io/dataset.h"
#include "pipeline/runner.h"
#include "view/live_view.h"
#include "view/server.h"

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
  std::string view;                   // [HOST:]PORT of the live viewer (empty: none)
};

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

// The console report of a run, from its summary.
void print_report(const RunArgs& a, const nlohmann::json& j) {
  const auto& t = j["timing_ms"];
  const double frames = j["frames"].get<double>();
  fmt::print("frames {}, tracked {} ({:.1f}%), maps {}, keyframes {}, map points {}, loops closed {}, maps merged {}\n",
             j["frames"].get<size_t>(), j["frames_tracked"].get<size_t>(),
             100.0 * j["frames_tracked"].get<double>() / frames, j["maps"].get<size_t>(), j["keyframes"].get<size_t>(),
             j["map_points"].get<size_t>(), j["loop_closures"].get<size_t>(), j["map_merges"].get<size_t>());
  if (!j["other_map_trajectories"].empty()) {
    std::string others;
    for (const auto& o : j["other_map_trajectories"]) {
      others += fmt::format(" trajectory_map{}.txt ({} frames)", o["map"].get<int>(), o["frames"].get<size_t>());
    }
    fmt::print("trajectory.txt holds map {} (the map that tracked the most frames); other maps:{}\n",
               j["trajectory_map"].get<int>(), others);
  }
  fmt::print("ms per frame (median): read {:.2f}; enhance {:.2f}, extract {:.2f}, track {:.2f}, total {:.2f}; latency {:.2f}, "
             "{:.1f} frames/s{}\n",
             t["read"]["median"].get<double>(), t["enhance"]["median"].get<double>(), t["extract"]["median"].get<double>(),
             t["track"]["median"].get<double>(), t["total"]["median"].get<double>(),
             t["latency"]["median"].get<double>(), j["throughput_fps"].get<double>(), a.lookahead ? " (look-ahead)" : "");
  if (j.contains("loaded_map")) {
    const auto& l = j["loaded_map"];
    fmt::print("loaded map {} ({} keyframes, {} points) in {:.0f} ms; {} frames localized in it ({:.1f}%)\n",
               a.load_map, l["keyframes"].get<size_t>(), l["points"].get<size_t>(), l["load_ms"].get<double>(),
               l["frames_localized"].get<size_t>(), 100.0 * l["localized_fraction"].get<double>());
  }
  if (j.contains("saved_map")) {
    const auto& s = j["saved_map"];
    fmt::print("saved map {} ({} keyframes, {} points, {} bytes) in {:.0f} ms\n", a.save_map,
               s["keyframes"].get<size_t>(), s["points"].get<size_t>(), s["bytes"].get<size_t>(),
               s["save_ms"].get<double>());
  }
  if (j.contains("blackouts")) {
    for (const auto& b : j["blackouts"]) {
      fmt::print("blackout {:.2f}-{:.2f} s: {}\n", b["start_s"].get<double>(), b["end_s"].get<double>(),
                 b["frames_to_resume"].is_null()
                     ? std::string("tracking did not resume")
                     : fmt::format("tracking resumed {} frames after the light returned, {}",
                                   b["frames_to_resume"].get<size_t>(),
                                   b["same_map"].get<bool>() ? "in the same map" : "in another map"));
    }
  }
  fmt::print("wrote {}/trajectory.txt, states.txt, diagnostics.txt, keyframes.txt, summary.json\n", a.out);
}

int run(const RunArgs& a) {
  pipeline::RunOptions o;
  o.dataset = a.dataset;
  o.dataset_options.fps = a.fps;
  o.dataset_options.color = io::ColorMode::AsIs;
  if (!a.camera_size.empty()) parse_size(a.camera_size, &o.dataset_options.capture_size);  // validated by CLI11
  o.config = a.config;
  o.frontend.enhancer = a.enhancer;
  o.frontend.models = a.models;
  o.frontend.seed = a.seed;
  o.frontend.mapping_thread = !a.no_thread;
  o.frontend.loop_closing = !a.no_loop_closing;
  o.frontend.lookahead = a.lookahead;
  o.frontend.load_map = a.load_map;
  o.frontend.localize_only = a.localize_only;
  o.out = a.out;
  o.realtime = a.realtime;
  o.start_frame = a.start_frame;
  o.max_frames = a.max_frames;
  o.blackouts.resize(a.blackout.size());
  for (size_t i = 0; i < a.blackout.size(); ++i) pipeline::parse_blackout(a.blackout[i], &o.blackouts[i]);  // validated
  o.save_map = a.save_map;
  o.progress = !a.quiet;
  // The viewer binds before the run starts (a port in use ends it at once) and stops after it.
  std::shared_ptr<view::ViewState> state;
  std::unique_ptr<view::Server> server;
  std::unique_ptr<view::LiveView> live;
  if (!a.view.empty()) {
    view::Endpoint e;
    view::parse_endpoint(a.view, &e);  // validated by CLI11
    state = std::make_shared<view::ViewState>();
    server = std::make_unique<view::Server>(e, state);
    live = std::make_unique<view::LiveView>(state);
    o.observer = live.get();
  }
  print_report(a, pipeline::run(o));
  return 0;
}

RunFn setup(CLI::App& sub) {
  auto a = std::make_shared<RunArgs>();
  sub.add_option("--dataset", a->dataset,
                 "Input sequence: tum:PATH, euroc:PATH, kitti:PATH, folder:PATH, video:FILE, bag:FILE[:TOPIC] (ROS 1; "
                 "the only image topic when none is named) or PATH; or a live "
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
      ->check(CLI::Validator([](std::string& v) { return pipeline::parse_blackout(v, nullptr); }, "START:SECONDS"));
  sub.add_option("--view", a->view,
                 "[HOST:]PORT — serve the web viewer while the run goes (map points, keyframes, trajectory, the "
                 "current frame raw and enhanced with its keypoints, state, light, timings); HOST defaults to "
                 "127.0.0.1 (this machine only), another host is said in the log; PORT 0 takes any free port")
      ->check(CLI::Validator([](std::string& v) { return view::parse_endpoint(v, nullptr); }, "[HOST:]PORT"));
  sub.add_flag("-q,--quiet", a->quiet, "No progress line");
  return [a] { return run(*a); };
}

Registration reg{"run", "Run monocular SLAM with low-light enhancement on a dataset", setup};

}  // namespace
}  // namespace darkslam::app
