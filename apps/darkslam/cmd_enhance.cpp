// darkslam enhance: runs an enhancer over an image, a folder of images or a dataset and writes
// the results (a dataset keeps its layout, timestamps and ground truth).
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "command.h"
#include "common/error.h"
#include "common/interrupt.h"
#include "common/progress.h"
#include "common/stats.h"
#include "common/timer.h"
#include "enhance/enhancer.h"
#include "io/atomic_file.h"
#include "io/dataset.h"
#include "io/dataset_writer.h"

namespace fs = std::filesystem;

namespace darkslam::app {

namespace {

struct EnhanceArgs {
  std::string enhancer;
  std::string in;
  fs::path out;
  fs::path models;
  fs::path json;  // dataset input: frames and per-frame enhancement time
  bool list = false;
  bool gray = false;
};

void print_methods() {
  std::printf("Enhancer specs: METHOD[:PARAM=VALUE,...][+denoise=KIND[,PARAM=VALUE,...]]...\n\n");
  for (const auto& m : enhance::list_methods()) {
    std::printf("%s\n    %s\n", m.name.c_str(), m.summary.c_str());
    std::printf("    parameters: %s\n", m.parameters.empty() ? "none" : m.parameters.c_str());
  }
}

// The image to write: the colour result where there is one (and --gray is not given).
const cv::Mat& result_image(const enhance::EnhanceOutput& out, bool gray) {
  return gray || out.color.empty() ? out.gray : out.color;
}

// 8-bit, gray stays gray, colour becomes BGR.
cv::Mat read_image(const fs::path& path) {
  cv::Mat image = cv::imread(path.string(), cv::IMREAD_ANYCOLOR);
  if (image.empty()) fail("cannot read image {}", path.string());
  if (image.channels() == 4) cv::cvtColor(image, image, cv::COLOR_BGRA2BGR);
  return image;
}

int run_enhance(const EnhanceArgs& args) {
  if (args.list) {
    print_methods();
    return 0;
  }
  if (args.enhancer.empty() || args.in.empty() || args.out.empty()) {
    std::fprintf(stderr, "darkslam enhance: --enhancer, --in and --out are required (or --list)\n");
    return 2;
  }
  enhance::EnhancerOptions options;
  options.models_dir = args.models;
  auto enhancer = enhance::make_enhancer(args.enhancer, options);
  spdlog::info("enhancer {}", enhancer->spec());
  enhance::EnhanceOutput out;

  const fs::path in_path(args.in);
  std::error_code ec;
  const bool is_dataset = !(fs::is_regular_file(in_path, ec) && io::is_image_file(in_path)) &&
                          io::detect_dataset_kind(in_path) != io::DatasetKind::Folder;
  if (!args.json.empty() && !is_dataset) fail("--json needs a dataset for --in (not an image or a plain folder)");
  if (fs::is_regular_file(in_path, ec) && io::is_image_file(in_path)) {
    enhancer->apply(read_image(in_path), out);
    io::ensure_directory(args.out);
    const fs::path target = args.out / (in_path.stem().string() + ".png");
    io::write_image_atomic(target, result_image(out, args.gray));
    spdlog::info("wrote {}", target.string());
    return 0;
  }

  // A plain folder of images: each on its own (sizes may differ), in name order, same names.
  if (io::detect_dataset_kind(in_path) == io::DatasetKind::Folder) {
    io::DatasetOptions folder_options;
    folder_options.fps = 1.0;  // the folder reader wants one; the images' timestamps do not matter here
    const auto folder = io::open_folder(in_path, folder_options);
    io::ensure_directory(args.out);
    Progress progress("enhance", folder->size());
    size_t done = 0;
    for (const auto& entry : folder->entries()) {
      enhancer->reset();  // unrelated photos: nothing carries over from one to the next
      enhancer->apply(read_image(in_path / entry.relative_path), out);
      io::write_image_atomic(args.out / entry.relative_path, result_image(out, args.gray));
      progress.update(++done);
    }
    progress.finish();
    spdlog::info("{} images enhanced into {}", done, args.out.string());
    return 0;
  }

  // A dataset: frames in order, written in its layout (a live source as a TUM layout, so that
  // enhance --enhancer none records a camera). Ctrl-C ends it with what was read written.
  install_interrupt_handler();
  auto dataset = io::open_dataset(args.in);
  io::DatasetWriter writer(*dataset, args.out);
  Progress progress("enhance", dataset->size());
  Stopwatch clock;
  std::vector<double> enhance_ms;
  // Flicker: mean absolute change of the output's mean brightness from one frame to the next
  // (on a static scene, what the method adds to the light's own changes).
  double previous_mean = -1, flicker_sum = 0;
  while (!interrupted()) {
    auto frame = dataset->next();
    if (!frame) break;
    Stopwatch t;
    enhancer->apply_at(frame->image, frame->t_ns, out);
    enhance_ms.push_back(t.elapsed_ms());
    const double mean = cv::mean(out.gray)[0];
    if (previous_mean >= 0) flicker_sum += std::fabs(mean - previous_mean);
    previous_mean = mean;
    writer.write(*frame, result_image(out, args.gray));
    progress.update(enhance_ms.size());
  }
  writer.finish();
  progress.finish();
  const Summary ms = summarize(enhance_ms);
  const double flicker = ms.count > 1 ? flicker_sum / static_cast<double>(ms.count - 1) : 0.0;
  spdlog::info("{} frames enhanced into {} ({:.1f} ms per frame for the enhancer, median {:.1f}; {:.1f} s in all); "
               "flicker {:.3f} levels (mean |change| of the output's mean brightness between frames)",
               ms.count, args.out.string(), ms.mean, ms.median, clock.elapsed_s(), flicker);
  if (!args.json.empty()) {
    const nlohmann::json j = {{"enhancer", enhancer->spec()},
                              {"input", args.in},
                              {"frames", ms.count},
                              {"gray", args.gray},
                              {"flicker_dn", flicker},
                              {"enhance_ms", {{"median", ms.median}, {"mean", ms.mean}, {"p95", ms.p95}}}};
    io::write_text_atomic(args.json, j.dump(2) + "\n");
  }
  return 0;
}

RunFn setup(CLI::App& sub) {
  auto args = std::make_shared<EnhanceArgs>();
  sub.add_option("--enhancer", args->enhancer,
                 "Enhancer spec, e.g. none, gamma:2, hist, clahe:clip=2,tiles=8, sci:medium, zerodce, "
                 "zerodcepp:scale=12, onnx:PATH,preset=enlightengan, sci:medium+denoise=bilateral (see --list)");
  sub.add_option("--in", args->in,
                 "An image file, a folder of images, or a dataset (TUM, EuRoC, KITTI, video; a spec as for "
                 "--dataset elsewhere)");
  sub.add_option("--out", args->out,
                 "Output folder: IMAGE.png for one image, the same file names for a folder, the same layout "
                 "(timestamps, ground truth, calibration) for a dataset; a video becomes a TUM layout");
  sub.add_option("--models", args->models,
                 "Folder of the learned models' weights (*.json + *.f32.bin); default $DARKSLAM_MODELS, then "
                 "../shared/models");
  sub.add_option("--json", args->json,
                 "With a dataset: write the frame count and the enhancer's time per frame (median, mean, p95 ms) "
                 "to this file");
  sub.add_flag("--gray", args->gray, "Write the gray image feature extraction uses, even where the method makes colour");
  sub.add_flag("--list", args->list, "Print every method with its parameters and defaults, and exit");
  return [args] { return run_enhance(*args); };
}

const Registration reg{"enhance", "Enhance low-light images, folders or datasets with a chosen method", setup};

}  // namespace

}  // namespace darkslam::app
