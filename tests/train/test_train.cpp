// darkslam-train-enhancer: the exported model runs through the project's kernels as trained,
// training lowers the loss and is deterministic and resumable, bad input is refused clearly.
#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <fstream>
#include <random>

#include "enhance/enhancer.h"
#include "generator.h"
#include "losses.h"
#include "support/test_support.h"
#include "trainer.h"

namespace darkslam::train {
namespace {

using test::TempDir;

// A textured 8-bit BGR image: blocks of random colour plus a gradient, scaled by `gain`.
cv::Mat synthetic_image(uint32_t seed, int w, int h, double gain) {
  cv::RNG rng(seed);
  cv::Mat img(h, w, CV_8UC3);
  for (int y = 0; y < h; y += 16) {
    for (int x = 0; x < w; x += 16) {
      cv::rectangle(img, cv::Rect(x, y, 16, 16), cv::Scalar(rng.uniform(20, 235), rng.uniform(20, 235), rng.uniform(20, 235)), cv::FILLED);
    }
  }
  cv::Mat f;
  img.convertTo(f, CV_8UC3, gain);
  return f;
}

// Folders low/ (dark) and normal/ (bright) with `n` images each.
void write_image_folders(const TempDir& dir, int n) {
  std::filesystem::create_directories(dir / "low");
  std::filesystem::create_directories(dir / "normal");
  for (int i = 0; i < n; ++i) {
    cv::imwrite((dir / "low" / ("l" + std::to_string(i) + ".png")).string(), synthetic_image(10 + i, 256, 200, 0.08));
    cv::imwrite((dir / "normal" / ("n" + std::to_string(i) + ".png")).string(), synthetic_image(50 + i, 256, 200, 1.0));
  }
}

// The enhancer's colour result (its gray one for a gray input).
cv::Mat enhance_with(enhance::Enhancer& e, const cv::Mat& in) {
  enhance::EnhanceOutput out;
  e.apply(in, out);
  return in.channels() == 3 && !out.color.empty() ? out.color : out.gray;
}

TrainOptions small_options(const TempDir& dir, int64_t steps) {
  TrainOptions o;
  o.low = {dir / "low"};
  o.normal = {dir / "normal"};
  o.out = dir / "model.json";
  o.steps = steps;
  o.batch = 2;
  o.crop = 96;
  o.scale = 3;
  o.log_every = 1;
  o.threads = 1;
  return o;
}

std::string read_bytes(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

TEST(Train, ExportedModelRunsThroughTheProjectKernelsAsInTorch) {
  TempDir dir;
  torch::manual_seed(3);
  CurveGenerator g;
  {
    torch::NoGradGuard no_grad;
    for (auto& p : g->parameters()) p.normal_(0.0, 0.3);  // curves far from the identity
  }
  export_weights(g, dir / "m.json", R"({"test": true})");
  const cv::Mat bgr = synthetic_image(7, 320, 240, 0.3);

  // Torch: the same u8 / 255 input, RGB planes.
  cv::Mat rgb, f;
  cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
  rgb.convertTo(f, CV_32FC3, 1.0 / 255.0);
  const auto x = torch::from_blob(f.data, {1, f.rows, f.cols, 3}, torch::kFloat32).permute({0, 3, 1, 2}).contiguous();
  torch::Tensor y;
  {
    torch::NoGradGuard no_grad;
    y = g->forward(x, 6).image.permute({0, 2, 3, 1}).contiguous();
  }
  // The project's kernels through the enhancer spec.
  auto enhancer = enhance::make_enhancer("learned:" + (dir / "m.json").string() + ",scale=6");
  const cv::Mat out = enhance_with(*enhancer, bgr);
  ASSERT_EQ(out.size(), bgr.size());
  double max_diff = 0.0, mean_change = 0.0;
  const float* t = y.data_ptr<float>();
  for (int r = 0; r < out.rows; ++r) {
    for (int c = 0; c < out.cols; ++c) {
      const cv::Vec3b o = out.channels() == 3 ? out.at<cv::Vec3b>(r, c) : cv::Vec3b::all(out.at<uint8_t>(r, c));
      for (int k = 0; k < 3; ++k) {
        const double expected = std::clamp(static_cast<double>(t[(r * out.cols + c) * 3 + k]), 0.0, 1.0) * 255.0;
        max_diff = std::max(max_diff, std::abs(expected - o[2 - k]));
        mean_change += std::abs(o[2 - k] - bgr.at<cv::Vec3b>(r, c)[2 - k]);
      }
    }
  }
  EXPECT_LE(max_diff, 1.0) << "8-bit rounding is the only difference allowed";
  EXPECT_GT(mean_change / (out.total() * 3), 5.0) << "the test model must change the image";
}

TEST(Train, ScaleZeroFollowsTheImageSize) {
  TempDir dir;
  CurveGenerator g;
  export_weights(g, dir / "m.json", "{}");
  auto e = enhance::make_enhancer("learned:" + (dir / "m.json").string());
  EXPECT_NE(e->spec().find("learned:"), std::string::npos);
  for (const cv::Size s : {cv::Size(240, 180), cv::Size(640, 480), cv::Size(1226, 370)}) {
    const cv::Mat out = enhance_with(*e, cv::Mat(s, CV_8UC1, cv::Scalar(30)));
    EXPECT_EQ(out.size(), s);
  }
}

TEST(Train, TrainingLowersTheLossAndWritesALoadableModel) {
  TempDir dir;
  write_image_folders(dir, 3);
  TrainOptions o = small_options(dir, 40);
  o.log_every = 10;
  o.lr = 1e-3;
  const TrainReport r = train_enhancer(o);
  ASSERT_TRUE(r.first_losses.count("exp") && r.last_losses.count("exp"));
  EXPECT_LT(r.last_losses.at("exp"), 0.7 * r.first_losses.at("exp")) << "the exposure term must fall";
  EXPECT_LT(r.last_losses.at("total"), r.first_losses.at("total"));
  EXPECT_TRUE(std::filesystem::is_regular_file(dir / "model.f32.bin"));
  EXPECT_TRUE(std::filesystem::is_regular_file(dir / "model.ckpt"));
  // The model brightens a dark frame.
  auto e = enhance::make_enhancer("learned:" + o.out.string());
  cv::Mat dark;
  cv::cvtColor(synthetic_image(99, 320, 240, 0.08), dark, cv::COLOR_BGR2GRAY);
  EXPECT_GT(cv::mean(enhance_with(*e, dark))[0], 1.5 * cv::mean(dark)[0]);
}

TEST(Train, DeterministicForASeedAndResumable) {
  TempDir a, b, c;
  for (const TempDir* d : {&a, &b, &c}) write_image_folders(*d, 2);
  TrainOptions oa = small_options(a, 4), ob = small_options(b, 4), oc = small_options(c, 2);
  train_enhancer(oa);
  train_enhancer(ob);
  EXPECT_EQ(read_bytes(a / "model.f32.bin"), read_bytes(b / "model.f32.bin")) << "same seed, same model";
  train_enhancer(oc);  // 2 steps, then resumed to 4
  oc.steps = 4;
  oc.resume = true;
  train_enhancer(oc);
  EXPECT_EQ(read_bytes(a / "model.f32.bin"), read_bytes(c / "model.f32.bin")) << "resumed = uninterrupted";
  TrainOptions od = small_options(b, 4);
  od.seed = 2;
  train_enhancer(od);
  EXPECT_NE(read_bytes(a / "model.f32.bin"), read_bytes(b / "model.f32.bin")) << "another seed, another model";
}

TEST(Train, BadInputIsRefusedNamingIt) {
  TempDir dir;
  write_image_folders(dir, 1);
  std::filesystem::create_directories(dir / "empty");
  TrainOptions o = small_options(dir, 1);
  o.low = {dir / "empty"};
  EXPECT_NE(test::error_message([&] { train_enhancer(o); }).find("--low"), std::string::npos);
  o.low = {dir / "missing"};
  EXPECT_NE(test::error_message([&] { train_enhancer(o); }).find("missing"), std::string::npos);
  o = small_options(dir, 1);
  test::write_file(dir / "low" / "broken.png", "not a png");
  EXPECT_NE(test::error_message([&] { train_enhancer(o); }).find("broken.png"), std::string::npos);
  std::filesystem::remove(dir / "low" / "broken.png");
  // Weights of another model as --init: the tensor is named.
  test::write_file(dir / "other.json",
                   R"({"model": "x", "bin": "other.f32.bin", "tensors": [{"name": "e_conv1.depth_conv.weight", "shape": [1], "offset_floats": 0}]})");
  test::write_file(dir / "other.f32.bin", std::string(4, '\0'));
  o.init = dir / "other.json";
  EXPECT_NE(test::error_message([&] { train_enhancer(o); }).find("e_conv1.depth_conv.weight"), std::string::npos);
  EXPECT_NE(test::error_message([] { LossWeights::parse("gan=1,nope=2"); }).find("nope"), std::string::npos);
  EXPECT_NE(test::error_message([] { LossWeights::parse("task=-1"); }).find("task"), std::string::npos);
  o = small_options(dir, 1);
  o.resume = true;
  EXPECT_NE(test::error_message([&] { train_enhancer(o); }).find("--resume"), std::string::npos);
  // `learned:` refuses weights of another model.
  EXPECT_NE(test::error_message([&] { enhance::make_enhancer("learned:" + (dir / "other.json").string()); }).find("train-enhancer"),
            std::string::npos);
  EXPECT_NE(test::error_message([] { enhance::make_enhancer("learned:no_such_model"); }).find("no_such_model"),
            std::string::npos);
}

TEST(Train, LowTakesADatasetAsItIs) {
  DARKSLAM_REQUIRE_SHARED();
  TempDir dir;
  write_image_folders(dir, 1);
  TrainOptions o = small_options(dir, 1);
  o.low = {test::shared_dir() / "data" / "slider_depth"};  // a TUM layout, no images of its own at the top
  o.max_per_source = 5;
  EXPECT_NO_THROW(train_enhancer(o));
}

TEST(Train, TaskLossPrefersConsistentRenderings) {
  // Two renderings of the same texture score better than two unrelated textures.
  const auto tex = [](uint32_t seed) {
    const cv::Mat g = synthetic_image(seed, 96, 96, 1.0);
    cv::Mat rgb, f;
    cv::cvtColor(g, rgb, cv::COLOR_BGR2RGB);
    rgb.convertTo(f, CV_32FC3, 1.0 / 255.0);
    return torch::from_blob(f.data, {1, 96, 96, 3}, torch::kFloat32).permute({0, 3, 1, 2}).clone();
  };
  const auto a = tex(1), b = tex(2);
  const auto noisy = (a + 0.02 * torch::randn_like(a)).clamp(0, 1);
  EXPECT_LT(task_loss(a, noisy).item<double>(), task_loss(a, b).item<double>());
}

TEST(Train, TheCliRunsTheTrainer) {
  const auto help = test::run_command(test::darkslam_exe().string() + " train-enhancer --help");
  EXPECT_EQ(help.exit_code, 0) << help.output;
  EXPECT_NE(help.output.find("--low"), std::string::npos) << help.output;
  const auto bad = test::run_command(test::darkslam_exe().string() + " train-enhancer --low /nonexistent --normal /nonexistent --out /tmp/x.json");
  EXPECT_EQ(bad.exit_code, 1) << bad.output;
  EXPECT_NE(bad.output.find("/nonexistent"), std::string::npos) << bad.output;
}

}  // namespace
}  // namespace darkslam::train
