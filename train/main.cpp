// darkslam-train-enhancer: trains DarkSLAM's own low-light enhancer (trainer.h). `darkslam
// train-enhancer ARGS` runs this program; it is built only when libtorch is installed
// (scripts/install-deps --train). Exit codes: 0 success, 1 runtime error, 2 usage error.
#include <CLI/CLI.hpp>
#include <spdlog/spdlog.h>
#include <torch/torch.h>

#include <cstdio>

#include "common/error.h"
#include "trainer.h"

int main(int argc, char** argv) {
  using namespace darkslam;
  CLI::App app{"Train DarkSLAM's low-light enhancer on unpaired low- and normal-light images"};
  app.name("darkslam train-enhancer");
  train::TrainOptions o;
  std::vector<std::string> low, normal;
  std::string out, init, loss;
  std::vector<double> pair_exposure;
  app.add_option("--low", low, "Low-light image folders or datasets (your own dark footage)")->required();
  app.add_option("--normal", normal, "Normal-light image folders or datasets")->required();
  app.add_option("--out", out, "The model to write: MODEL.json (+ MODEL.f32.bin, MODEL.ckpt)")->required();
  app.add_option("--init", init, "Start from these weights (a weight manifest, e.g. the shipped model)");
  app.add_flag("--resume", o.resume, "Continue from MODEL.ckpt (same options)");
  app.add_option("--steps", o.steps, "Total training steps")->capture_default_str();
  app.add_option("--seed", o.seed, "Seed of the initialization and of every random draw")->capture_default_str();
  app.add_option("--batch", o.batch, "Low crops per step (and as many noisy pairs and normal crops)")->capture_default_str();
  app.add_option("--crop", o.crop, "Square crop size [px]")->capture_default_str();
  app.add_option("--scale", o.scale, "The network runs at 1/scale of the crop")->capture_default_str();
  app.add_option("--max-side", o.max_side, "Images are scaled down to this longer side [px]")->capture_default_str();
  app.add_option("--max-per-source", o.max_per_source, "At most this many images of each source")->capture_default_str();
  app.add_option("--lr", o.lr, "Adam learning rate")->capture_default_str();
  app.add_option("--exposure-target", o.exposure_target, "Zero-DCE's exposure target E")->capture_default_str();
  app.add_option("--pair-exposure", pair_exposure, "MIN MAX light of the task loss's noisy renderings")->expected(2);
  app.add_option("--loss", loss, "Loss weights, e.g. gan=1,local=1,sfp=1,exp=10,spa=1,col=5,tv=200,task=1 (0: off)");
  app.add_option("--checkpoint-every", o.checkpoint_every, "Steps between checkpoints")->capture_default_str();
  app.add_option("--log-every", o.log_every, "Steps between progress lines")->capture_default_str();
  app.add_option("--threads", o.threads, "Threads (0: all cores)")->capture_default_str();
  app.failure_message(CLI::FailureMessage::help);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    return rc == 0 ? 0 : 2;
  }
  spdlog::set_pattern("[%H:%M:%S.%e] %^%l%$ %v");
  try {
    for (const auto& s : low) o.low.emplace_back(s);
    for (const auto& s : normal) o.normal.emplace_back(s);
    o.out = out;
    o.init = init;
    if (!loss.empty()) o.weights = train::LossWeights::parse(loss);
    if (pair_exposure.size() == 2) {
      o.min_exposure = pair_exposure[0];
      o.max_exposure = pair_exposure[1];
    }
    for (int i = 1; i < argc; ++i) o.command_line += (i > 1 ? " " : "") + std::string(argv[i]);
    o.command_line = "darkslam train-enhancer " + o.command_line;
    train::train_enhancer(o);
  } catch (const Error& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  } catch (const c10::Error& e) {
    std::fprintf(stderr, "error (libtorch): %s\n", e.what_without_backtrace());
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }
  return 0;
}
