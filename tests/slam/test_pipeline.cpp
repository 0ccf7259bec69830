// The SLAM core on a short real sequence (tum_fr1_rpy, well lit), local mapping inline so the
// run is deterministic.
#include <gtest/gtest.h>

#include "eval/evaluate.h"
#include "io/dataset.h"
#include "io/settings.h"
#include "slam/system.h"
#include "support/test_support.h"

using namespace darkslam;

TEST(SlamPipeline, TumFr1RpyFirst300Frames) {
  DARKSLAM_REQUIRE_SHARED();
  const auto root = test::shared_dir() / "data" / "tum_fr1_rpy";
  auto dataset = io::open_dataset(root.string());
  const geometry::PinholeCamera camera(*dataset->camera());
  slam::SlamOptions options = slam::SlamOptions::from(io::Settings::load(root / "camera.yaml"));
  options.local_mapping_thread = false;
  slam::System system(camera, options);

  io::Trajectory estimate;
  size_t n = 0, not_initialized_with_reason = 0;
  std::optional<size_t> first_ok;
  while (auto f = dataset->next()) {
    if (f->index >= 300) break;
    const auto r = system.process(f->image, f->t_ns, f->index);
    ++n;
    if (r.outcome.state == io::TrackingState::NotInitialized && !r.outcome.note.empty()) ++not_initialized_with_reason;
    if (r.T_w_c) {
      estimate.push_back({f->t_ns, *r.T_w_c});
      if (!first_ok) first_ok = f->index;
    }
  }
  system.finish();
  ASSERT_TRUE(first_ok.has_value()) << "never initialized";
  EXPECT_LT(*first_ok, 200u);
  EXPECT_EQ(not_initialized_with_reason, *first_ok) << "every frame before initialization says why";
  const double tracked_after_init = static_cast<double>(estimate.size()) / static_cast<double>(n - *first_ok);
  EXPECT_GT(tracked_after_init, 0.7);

  eval::EvalOptions eo;
  eo.align.rotation = eval::RotationSource::Orientations;
  eo.frames = eval::dataset_frame_span(root.string());
  const auto result = eval::evaluate(estimate, *dataset->ground_truth(), eo);
  EXPECT_LT(result.ate_m.rmse, 0.05) << "ATE RMSE (Sim3) in metres";
  EXPECT_LT(result.aoe_deg.median, 5.0);
  const auto m = system.current_map();
  EXPECT_GT(m.keyframes, 5u);
  EXPECT_GT(m.points, 300u);
}
