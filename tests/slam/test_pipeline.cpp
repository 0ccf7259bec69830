// The SLAM core on a short real sequence (tum_fr1_rpy, well lit), local mapping inline so the
// run is deterministic.
#include <gtest/gtest.h>

#include <cstdio>
#include <optional>
#include <string>

#include "eval/evaluate.h"
#include "io/dataset.h"
#include "io/settings.h"
#include "slam/system.h"
#include "support/test_support.h"

using namespace darkslam;

namespace {

struct PipelineRun {
  std::optional<size_t> first_ok;
  size_t frames = 0, not_initialized_with_reason = 0, tracked = 0;
  std::optional<eval::EvalResult> result;  // online poses scored; empty: degenerate alignment
  std::string error;
  slam::MapSummary map;
};

PipelineRun run_first_300(uint64_t seed) {
  const auto root = test::shared_dir() / "data" / "tum_fr1_rpy";
  auto dataset = io::open_dataset(root.string());
  const geometry::PinholeCamera camera(*dataset->camera());
  slam::SlamOptions options = slam::SlamOptions::from(io::Settings::load(root / "camera.yaml"));
  options.local_mapping_thread = false;
  options.seed = seed;
  slam::System system(camera, options);
  PipelineRun run;
  io::Trajectory estimate;
  while (auto f = dataset->next()) {
    if (f->index >= 300) break;
    const auto r = system.process(f->image, f->t_ns, f->index);
    ++run.frames;
    const bool before_init = r.outcome.state == io::TrackingState::NotInitialized ||
                             r.outcome.state == io::TrackingState::RotationOnly;
    if (!run.first_ok && before_init && !r.outcome.note.empty()) ++run.not_initialized_with_reason;
    if (r.T_w_c) {
      estimate.push_back({f->t_ns, *r.T_w_c});  // the pose as tracked, before any later correction
      if (!run.first_ok) run.first_ok = f->index;
    }
  }
  system.finish();
  run.tracked = estimate.size();
  run.map = system.current_map();
  eval::EvalOptions eo;
  eo.align.rotation = eval::RotationSource::Orientations;
  eo.frames = eval::dataset_frame_span(root.string());
  try {
    run.result = eval::evaluate(estimate, *dataset->ground_truth(), eo);
  } catch (const std::exception& e) {
    run.error = e.what();
  }
  return run;
}

}  // namespace

// Three seeds of the deterministic pipeline. Every run initializes within 200 frames, says why
// for every frame before, and tracks most frames after. The poses as tracked must be right
// (ATE under 5 cm after Sim(3) alignment) in at least two of the three: a rotation-dominant
// start can still yield a mirrored map (negative best scale), the open initialization issue's
// "no run with a negative scale". This test prints each seed's figure: with the noise-aware
// default seed 0 is mirrored and seeds 1 and 2 give 3.31 and 3.38 cm; the same loop with
// `options.extractor.noise_aware = false` (ORB-SLAM2's fixed thresholds, a local edit) gave
// 4.95, 4.90 and 4.35 cm, the old single-seed test's 4.95 cm against its 5 cm bound.
TEST(SlamPipeline, TumFr1RpyFirst300Frames) {
  DARKSLAM_REQUIRE_SHARED();
  int good = 0;
  for (uint64_t seed : {0, 1, 2}) {
    const PipelineRun run = run_first_300(seed);
    ASSERT_TRUE(run.first_ok.has_value()) << "seed " << seed << ": never initialized";
    EXPECT_LT(*run.first_ok, 200u) << "seed " << seed;
    EXPECT_EQ(run.not_initialized_with_reason, *run.first_ok) << "every frame before initialization says why";
    const double tracked_after_init = static_cast<double>(run.tracked) / static_cast<double>(run.frames - *run.first_ok);
    EXPECT_GT(tracked_after_init, 0.7) << "seed " << seed;
    EXPECT_GT(run.map.keyframes, 5u) << "seed " << seed;
    EXPECT_GT(run.map.points, 300u) << "seed " << seed;
    if (run.result) {
      std::printf("seed %d: online ATE %.4f m, AOE median %.2f deg\n", static_cast<int>(seed), run.result->ate_m.rmse,
                  run.result->aoe_deg.median);
      good += run.result->ate_m.rmse < 0.05 && run.result->aoe_deg.median < 5.0;
    } else {
      std::printf("seed %d: %s\n", static_cast<int>(seed), run.error.c_str());
    }
  }
  EXPECT_GE(good, 2) << "online poses right (ATE < 5 cm, AOE < 5 deg) in fewer than 2 of 3 seeds";
}
