// The public API (include/darkslam/darkslam.h) over the run pipeline (src/pipeline/): the same
// Frontend and Recorder that `darkslam run` drives, one frame per track() call.
#include "darkslam/darkslam.h"

#include "common/error.h"
#include "common/timer.h"
#include "enhance/enhancer.h"
#include "eval/evaluate_files.h"
#include "io/atomic_file.h"
#include "io/dataset.h"
#include "io/settings.h"
#include "io/state_log.h"
#include "pipeline/frontend.h"
#include "pipeline/stepper.h"

namespace darkslam {
namespace {

// The public enum lists io::TrackingState's states in the same order.
static_assert(static_cast<int>(TrackingState::NotInitialized) == static_cast<int>(io::TrackingState::NotInitialized) &&
              static_cast<int>(TrackingState::Ok) == static_cast<int>(io::TrackingState::Ok) &&
              static_cast<int>(TrackingState::Lost) == static_cast<int>(io::TrackingState::Lost) &&
              static_cast<int>(TrackingState::RotationOnly) == static_cast<int>(io::TrackingState::RotationOnly));
TrackingState public_state(io::TrackingState s) { return static_cast<TrackingState>(s); }

std::vector<StampedPose> public_poses(const io::Trajectory& t) {
  std::vector<StampedPose> out;
  out.reserve(t.size());
  for (const auto& p : t) out.push_back({p.t_ns, p.T_w_c.matrix()});
  return out;
}

pipeline::FrontendOptions frontend_options(const Options& o) {
  pipeline::FrontendOptions f;
  f.enhancer = o.enhancer;
  f.models = o.models;
  f.vocabulary = o.vocabulary;
  f.seed = o.seed;
  f.mapping_thread = o.mapping_thread;
  f.loop_closing = o.loop_closing;
  f.load_map = o.load_map;
  f.localize_only = o.localize_only;
  return f;
}

io::CameraParams settings_camera(const io::Settings& settings, const std::string& file) {
  const auto cam = settings.camera();
  if (!cam) fail("{}: no camera intrinsics (expected Camera.fx, Camera.fy, Camera.cx, Camera.cy)", file);
  return *cam;
}

}  // namespace

std::string version() { return DARKSLAM_VERSION; }

std::string to_string(TrackingState state) { return io::to_string(static_cast<io::TrackingState>(state)); }

struct System::Impl {
  Impl(io::Settings settings, const io::CameraParams& camera, const Options& o)
      : options(o),
        frontend(std::move(settings), camera, frontend_options(o)),
        stepper(frontend, o.pace_to_mapping && o.mapping_thread) {}
  Options options;
  pipeline::Frontend frontend;
  pipeline::Stepper stepper;  // after frontend
  pipeline::RunClock clock;
  std::optional<int64_t> first_t_ns, last_t_ns;
  size_t n_frames = 0;
  std::vector<StampedPose> tracked;  // as tracked, before finish()
  bool finished = false;
};

System::System(const std::string& settings_file, const Options& options) {
  io::Settings settings = io::Settings::load(settings_file);
  const io::CameraParams camera = settings_camera(settings, settings_file);
  impl_ = std::make_unique<Impl>(std::move(settings), camera, options);
}

System::System(const Camera& c, const Options& options) {
  if (!(c.fx > 0 && c.fy > 0)) fail("darkslam::Camera: fx and fy must be positive, got fx {} fy {}", c.fx, c.fy);
  if (c.width < 0 || c.height < 0) fail("darkslam::Camera: width and height must be >= 0, got {}x{}", c.width, c.height);
  io::CameraParams camera;
  camera.fx = c.fx, camera.fy = c.fy, camera.cx = c.cx, camera.cy = c.cy;
  camera.k1 = c.k1, camera.k2 = c.k2, camera.p1 = c.p1, camera.p2 = c.p2, camera.k3 = c.k3;
  camera.width = c.width, camera.height = c.height, camera.fps = c.fps;
  impl_ = std::make_unique<Impl>(io::Settings{}, camera, options);
}

System::~System() = default;

TrackResult System::track(const cv::Mat& image, int64_t t_ns) {
  Impl& s = *impl_;
  if (s.finished) fail("track() after finish(): make a new darkslam::System for another run");
  if (image.empty() || image.depth() != CV_8U || (image.channels() != 1 && image.channels() != 3)) {
    fail("frame {} (t_ns {}): expected an 8-bit gray or BGR image, got {} channels of depth {}", s.n_frames, t_ns,
         image.channels(), image.depth());
  }
  if (s.last_t_ns && t_ns <= *s.last_t_ns) {
    fail("frame {}: t_ns {} does not increase (the previous frame's is {})", s.n_frames, t_ns, *s.last_t_ns);
  }
  if (!s.first_t_ns) s.first_t_ns = t_ns;
  s.last_t_ns = t_ns;
  pipeline::SourceFrame source;
  source.frame.image = image;
  source.frame.t_ns = t_ns;
  source.frame.index = s.n_frames++;
  source.due_s = static_cast<double>(t_ns - *s.first_t_ns) * 1e-9;
  source.arrival_s = s.clock.elapsed_s();
  pipeline::PreparedFrame p = s.frontend.prepare(std::move(source), s.stepper.extract_ahead());
  const pipeline::FrameStep step = s.stepper.track(p, s.clock);
  const slam::FrameResult& r = step.result;

  TrackResult out;
  out.state = public_state(r.outcome.state);
  out.map_id = r.outcome.map_id;
  out.keypoints = r.n_keypoints;
  out.inliers = r.outcome.inliers;
  out.enhance_ms = step.times.enhance;
  out.extract_ms = step.times.extract;
  out.track_ms = step.times.track;
  if (r.T_w_c) {
    out.T_w_c = r.T_w_c->matrix();
    s.tracked.push_back({t_ns, *out.T_w_c});
  }
  return out;
}

void System::finish() {
  if (impl_->finished) return;
  impl_->finished = true;
  if (impl_->frontend.started()) impl_->frontend.system().finish();
}

std::vector<StampedPose> System::trajectory() const {
  if (!impl_->finished || !impl_->frontend.started()) return impl_->tracked;
  return public_poses(impl_->frontend.system().frame_trajectory());
}

std::vector<StampedPose> System::keyframes() const {
  if (!impl_->frontend.started()) return {};
  return public_poses(impl_->frontend.system().keyframe_trajectory());
}

std::vector<MapPoint> System::map_points() const {
  if (!impl_->frontend.started()) return {};
  std::vector<MapPoint> out;
  for (const auto& p : impl_->frontend.system().map_points()) out.push_back({p.id, p.p_w, p.observations});
  return out;
}

int System::n_maps() const {
  return impl_->frontend.started() ? static_cast<int>(impl_->frontend.system().n_maps()) : 0;
}

size_t System::save_map(const std::string& file) {
  if (!impl_->frontend.started()) fail("save_map({}): no frame has been tracked, there is no map", file);
  return impl_->frontend.system().save_map(file);
}

std::string System::write_outputs(const std::string& out_dir) const {
  const Impl& s = *impl_;
  if (!s.finished) fail("write_outputs({}): call finish() first", out_dir);
  if (!s.frontend.started()) fail("write_outputs({}): no frame was tracked", out_dir);
  io::ensure_directory(out_dir);
  pipeline::RunInfo info;
  info.dataset = "library";
  info.seed = s.options.seed;
  info.run_s = s.clock.elapsed_s();
  info.load_map = s.options.load_map;
  info.localize_only = s.options.localize_only;
  return s.stepper.recorder().write(out_dir, s.frontend, info).dump(2);
}

cv::Mat enhance_image(const cv::Mat& image, const std::string& spec, const std::string& models) {
  enhance::EnhancerOptions o;
  o.models_dir = models;
  auto enhancer = enhance::make_enhancer(spec, o);
  enhance::EnhanceOutput out;
  enhancer->apply(image, out);
  return out.gray;
}

std::string evaluate(const std::string& ground_truth, const std::string& estimate, const std::string& dataset,
                     const std::string& states) {
  eval::EvalFiles files;
  files.gt = ground_truth;
  files.est = estimate;
  files.dataset = dataset;
  files.states = states;
  return eval::evaluate_files(files, eval::EvalOptions{}).json.dump(2);
}

struct Dataset::Impl {
  std::unique_ptr<io::Dataset> dataset;
};

Dataset::Dataset(const std::string& spec, double fps) : impl_(std::make_unique<Impl>()) {
  io::DatasetOptions o;
  o.fps = fps;
  o.color = io::ColorMode::AsIs;
  impl_->dataset = io::open_dataset(spec, o);
}

Dataset::~Dataset() = default;

std::optional<Dataset::Frame> Dataset::next() {
  auto f = impl_->dataset->next();
  if (!f) return std::nullopt;
  return Frame{f->image, f->t_ns, f->index};
}

size_t Dataset::size() const { return impl_->dataset->size(); }

std::string Dataset::settings_file() const {
  const auto& f = impl_->dataset->settings_file();
  return f ? f->string() : std::string();
}

}  // namespace darkslam
