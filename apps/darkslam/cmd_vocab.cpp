// darkslam vocab: train a bag-of-words vocabulary from images with our ORB extractor, and show
// what a vocabulary file holds.
//
//   darkslam vocab train --images SRC [SRC ...] --out FILE [--k 10] [--depth 5] [--features 1000]
//                        [--max-images N] [--seed S] ...
//   darkslam vocab info FILE [--time]
#include <fmt/format.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <filesystem>
#include <memory>
#include <optional>

#include "command.h"
#include "common/error.h"
#include "common/progress.h"
#include "common/stats.h"
#include "common/timer.h"
#include "feature/orb_extractor.h"
#include "io/dataset.h"
#include "io/settings.h"
#include "place/vocabulary.h"

namespace fs = std::filesystem;

namespace darkslam::app {
namespace {

struct TrainArgs {
  std::vector<std::string> images;
  std::string out;
  int k = 10;
  int depth = 5;
  int features = 1000;
  size_t max_images = 0;
  uint64_t seed = 1;
  int max_iterations = place::VocabularyOptions{}.max_iterations;
  std::string weighting = "tf-idf";
  std::string config;
  bool quiet = false;
};

struct InfoArgs {
  std::string file;
  bool time = false;
  int repeats = 5;
};

// One opened image source and how many of its images are used.
struct Source {
  std::string spec;
  std::unique_ptr<io::Dataset> dataset;
  size_t size = 0;
  size_t used = 0;
};

// Frame count of a source; sequential sources of unknown length are counted by reading them.
size_t count_frames(io::Dataset& d) {
  if (d.size() > 0 || dynamic_cast<io::ImageListDataset*>(&d) != nullptr) return d.size();
  size_t n = 0;
  while (d.next()) ++n;
  d.rewind();
  return n;
}

// Positions 0 .. total-1 to use: all, or `max` spread evenly over the whole range.
std::vector<size_t> spread(size_t total, size_t max) {
  std::vector<size_t> out;
  if (max == 0 || max >= total) {
    for (size_t i = 0; i < total; ++i) out.push_back(i);
  } else {
    for (size_t i = 0; i < max; ++i) out.push_back(i * total / max);
  }
  return out;
}

// Reads the selected frames of one source in order, handing each to `take`.
template <typename Take>
void read_selected(Source& s, const std::vector<size_t>& local, Take&& take) {
  if (auto* list = dynamic_cast<io::ImageListDataset*>(s.dataset.get())) {
    for (size_t i : local) take(list->load(i).image);
    return;
  }
  size_t position = 0, next = 0;
  s.dataset->rewind();
  while (next < local.size()) {
    auto frame = s.dataset->next();
    if (!frame) fail("{}: ended after {} frames, expected {}", s.spec, position, s.size);
    if (position++ == local[next]) {
      take(frame->image);
      ++next;
    }
  }
}

int run_train(const TrainArgs& args) {
  if (args.features < 1) fail("--features {} (expected a positive count)", args.features);
  const place::Weighting weighting = place::parse_weighting(args.weighting);
  place::VocabularyOptions options;
  options.k = args.k;
  options.depth = args.depth;
  options.weighting = weighting;
  options.seed = args.seed;
  options.max_iterations = args.max_iterations;
  options.validate();

  feature::OrbExtractorOptions orb;
  if (!args.config.empty()) orb = feature::OrbExtractorOptions::from(io::Settings::load(args.config));
  orb.n_features = args.features;
  orb.validate();

  // Sources and the images taken from them: --max-images spread evenly over all of them.
  std::vector<Source> sources;
  size_t total = 0;
  for (const auto& spec : args.images) {
    io::DatasetOptions dopt;
    dopt.color = io::ColorMode::Gray;
    dopt.fps = 1.0;  // a plain folder needs a frame rate; timestamps play no part here
    dopt.mixed_sizes = true;  // photos, not a sequence: landscape and portrait may mix
    Source s{spec, io::open_dataset(spec, dopt)};
    s.size = count_frames(*s.dataset);
    if (s.size == 0) fail("{}: no images", spec);
    total += s.size;
    sources.push_back(std::move(s));
  }
  const std::vector<size_t> chosen = spread(total, args.max_images);
  std::vector<std::vector<size_t>> local(sources.size());
  for (size_t g : chosen) {
    size_t s = 0, offset = 0;
    while (g >= offset + sources[s].size) offset += sources[s++].size;
    local[s].push_back(g - offset);
  }

  // Features, extracted in parallel in batches (one extractor per thread; the extractor's
  // output depends only on the image, so the result does not depend on the schedule).
  std::vector<cv::Mat> descriptors(chosen.size());
  tbb::enumerable_thread_specific<std::unique_ptr<feature::OrbExtractor>> extractors(
      [&] { return std::make_unique<feature::OrbExtractor>(orb); });
  Progress progress("vocab: extracting features", chosen.size(), !args.quiet);
  constexpr size_t kBatch = 16;
  std::vector<cv::Mat> batch;
  size_t done = 0, n_features = 0;
  auto flush = [&] {
    tbb::parallel_for(size_t{0}, batch.size(), [&](size_t i) {
      std::vector<cv::KeyPoint> keypoints;
      extractors.local()->extract(batch[i], keypoints, descriptors[done + i]);
    });
    for (size_t i = 0; i < batch.size(); ++i) n_features += static_cast<size_t>(descriptors[done + i].rows);
    done += batch.size();
    batch.clear();
    progress.update(done);
  };
  for (size_t s = 0; s < sources.size(); ++s) {
    sources[s].used = local[s].size();
    read_selected(sources[s], local[s], [&](const cv::Mat& image) {
      batch.push_back(image);
      if (batch.size() == kBatch) flush();
    });
  }
  flush();
  progress.finish(fmt::format("{} features", n_features));

  // What the file records about its making (no paths or dates, so a rerun gives the same bytes).
  std::string images;
  for (const auto& s : sources) {
    images += fmt::format("{}{} ({} of {} images)", images.empty() ? "" : ", ", s.dataset->name(), s.used, s.size);
  }
  options.description = fmt::format("images: {}; {}; k {}, L {}, {}, seed {}, max iterations {}", images,
                                    orb.describe(), args.k, args.depth, to_string(weighting), args.seed,
                                    args.max_iterations);

  std::unique_ptr<Progress> stage_progress;
  std::string stage_name;
  auto on_progress = [&](const std::string& stage, size_t d, size_t of) {
    if (stage != stage_name) {
      if (stage_progress) stage_progress->finish();
      stage_name = stage;
      stage_progress = std::make_unique<Progress>("vocab: " + stage, of, !args.quiet);
    }
    stage_progress->update(d);
  };
  Stopwatch clock;
  const place::Vocabulary vocabulary = place::Vocabulary::train(descriptors, options, on_progress);
  if (stage_progress) stage_progress->finish();
  vocabulary.save(args.out);
  fmt::print("{}", vocabulary.summary());
  fmt::print("clustering and weights took {:.1f} s; wrote {} ({} bytes)\n", clock.elapsed_s(), args.out,
             fs::file_size(args.out));
  return 0;
}

int run_info(const InfoArgs& args) {
  if (args.repeats < 1) fail("--repeats {} (expected at least 1)", args.repeats);
  Stopwatch clock;
  place::Vocabulary vocabulary = place::Vocabulary::load(args.file);
  std::vector<double> ms{clock.elapsed_ms()};
  if (args.time) {
    for (int i = 1; i < args.repeats; ++i) {
      clock.restart();
      vocabulary = place::Vocabulary::load(args.file);
      ms.push_back(clock.elapsed_ms());
    }
  }
  fmt::print("file               {} ({} bytes)\n", args.file, fs::file_size(args.file));
  fmt::print("{}", vocabulary.summary());
  if (args.time) {
    const Summary s = summarize(ms);
    fmt::print("load time          median {:.1f} ms, min {:.1f} ms, max {:.1f} ms over {} loads (first {:.1f} ms)\n",
               s.median, s.min, s.max, ms.size(), ms.front());
  }
  return 0;
}

RunFn setup(CLI::App& sub) {
  sub.require_subcommand(1);
  auto train = std::make_shared<TrainArgs>();
  CLI::App* t = sub.add_subcommand("train", "Train a vocabulary tree on the ORB descriptors of a set of images");
  t->add_option("--images", train->images,
                "Image sources, one or more: a folder of images, or a dataset (tum:PATH, euroc:PATH, kitti:PATH, "
                "video:FILE, or a PATH whose layout is detected)")
      ->required()
      ->expected(1, -1);
  t->add_option("--out", train->out, "Vocabulary file to write (.dsv)")->required();
  t->add_option("--k", train->k, "Branching factor of the tree (2 .. 64)")->capture_default_str();
  t->add_option("--depth", train->depth, "Depth L of the tree: levels below the root (1 .. 10)")
      ->capture_default_str();
  t->add_option("--features", train->features, "ORB features extracted per image")->capture_default_str();
  t->add_option("--max-images", train->max_images,
                "Use at most N images, spread evenly over all sources in order (0: all)")
      ->capture_default_str();
  t->add_option("--seed", train->seed, "Seed of the k-means++ seeding: the same seed and images give the same file")
      ->capture_default_str();
  t->add_option("--max-iterations", train->max_iterations,
                "k-medians iterations per node at most (fewer when assignments settle)")
      ->capture_default_str();
  t->add_option("--weighting", train->weighting, "Word weighting: tf-idf, tf, idf or binary")->capture_default_str();
  t->add_option("--config", train->config,
                "Settings YAML whose ORBextractor.* keys configure the extractor (the vocabulary must match the "
                "extractor it is used with; --features overrides nFeatures)");
  t->add_flag("-q,--quiet", train->quiet, "No progress lines");

  auto info = std::make_shared<InfoArgs>();
  CLI::App* i = sub.add_subcommand("info", "Print what a vocabulary file holds: k, L, words, weighting, training");
  i->add_option("file", info->file, "Vocabulary file (.dsv)")->required();
  i->add_flag("--time", info->time, "Also measure the load time (median of --repeats loads)");
  i->add_option("--repeats", info->repeats, "Loads timed with --time")->capture_default_str();

  return [train, info, t, i]() -> int {
    if (t->parsed()) return run_train(*train);
    if (i->parsed()) return run_info(*info);
    return 2;
  };
}

Registration reg{"vocab", "Bag-of-words vocabulary: train one from images, or show a vocabulary file", setup};

}  // namespace
}  // namespace darkslam::app
