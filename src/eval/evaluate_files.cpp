#include "eval/evaluate_files.h"

#include "eval/report.h"
#include "io/state_log.h"

namespace darkslam::eval {

EvalFileResult evaluate_files(const EvalFiles& files, const EvalOptions& options) {
  EvalFileResult r;
  r.options = options;
  EvalOptions& o = r.options;
  std::vector<int64_t> frame_times;
  if (!files.frames.empty()) frame_times = read_frame_times(files.frames);
  if (!files.dataset.empty()) frame_times = dataset_frame_times(files.dataset);
  if (!frame_times.empty()) o.frames = TimeSpan{frame_times.front(), frame_times.back()};

  std::optional<io::TrajectoryFormat> format;
  if (!files.format.empty()) format = io::parse_trajectory_format(files.format);
  const std::vector<int64_t>* kitti_times = frame_times.empty() ? nullptr : &frame_times;
  r.est = read_trajectory_for_eval(files.est, format, false, kitti_times, &r.est_nan);
  r.gt = read_trajectory_for_eval(files.gt, format, true, kitti_times, &r.gt_nan);
  r.result = evaluate(r.est, r.gt, o);
  r.json = to_json(r.result, o);
  if (!files.states.empty()) {
    r.tracking = summarize_states(io::read_state_log(files.states));
    r.json["tracking"] = to_json(*r.tracking);
  }
  return r;
}

}  // namespace darkslam::eval
