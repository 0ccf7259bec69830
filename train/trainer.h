// The training loop of `darkslam train-enhancer`: alternating critic and generator updates
// (Adam), progress with the time left, checkpoints that resume exactly, and the export of the
// generator in the project's weight format.
#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

namespace darkslam::train {

// The weight of each loss term (0 turns it off: the ablations).
struct LossWeights {
  double gan = 1.0;     // global relativistic LSGAN (EnlightenGAN)
  double local = 1.0;   // local patch LSGAN (EnlightenGAN)
  double sfp = 1.0;     // self-feature preservation (fixed gradient features, see losses.h)
  double exp = 10.0;    // Zero-DCE exposure control
  double spa = 1.0;     // Zero-DCE spatial consistency
  double col = 5.0;     // Zero-DCE colour constancy
  double tv = 200.0;    // Zero-DCE illumination smoothness
  double task = 1.0;    // repeatable corners and matchable patches between noisy renderings
  // "gan=1,task=0,...": Error naming the key for an unknown key or a value that is not a
  // non-negative number.
  static LossWeights parse(const std::string& text);
  std::string describe() const;
  std::map<std::string, double*> fields();
};

struct TrainOptions {
  std::vector<std::filesystem::path> low, normal;  // image folders or datasets
  std::filesystem::path out;                       // MODEL.json (+ MODEL.f32.bin, MODEL.ckpt, MODEL.train.json)
  std::filesystem::path init;                      // start from these weights (a weight manifest)
  bool resume = false;                             // continue from MODEL.ckpt
  int64_t steps = 3000;
  uint64_t seed = 1;
  int batch = 4;          // low crops per step (and as many noisy pairs and normal crops)
  int crop = 192;         // [px] square crops
  int scale = 6;          // the network runs at 1/scale (6 on 320-px images = 12 on 640x480)
  int max_side = 320;     // [px] images are scaled down to this longer side when loaded
  int max_per_source = 400;
  double lr = 1e-4;
  double exposure_target = 0.5;
  double min_exposure = 0.01, max_exposure = 0.5;  // the noisy pairs' light, relative to the source
  int checkpoint_every = 500;
  int log_every = 50;
  int threads = 0;        // 0: all cores
  LossWeights weights;
  std::string command_line;  // written into the model's provenance

  void validate() const;
};

struct TrainReport {
  int64_t steps_done = 0;
  double seconds = 0.0;
  std::map<std::string, double> first_losses, last_losses;  // means over the first / last log window
};

TrainReport train_enhancer(const TrainOptions& options);

}  // namespace darkslam::train
