#include "trainer.h"

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <nlohmann/json.hpp>
#include <spdlog/spdlog.h>
#include <torch/torch.h>

#include <chrono>
#include <fstream>
#include <sstream>

#include "common/error.h"
#include "data.h"
#include "discriminator.h"
#include "generator.h"
#include "losses.h"

namespace darkslam::train {

std::map<std::string, double*> LossWeights::fields() {
  return {{"gan", &gan}, {"local", &local}, {"sfp", &sfp}, {"exp", &exp},
          {"spa", &spa}, {"col", &col},     {"tv", &tv},   {"task", &task}};
}

LossWeights LossWeights::parse(const std::string& text) {
  LossWeights w;
  auto fields = w.fields();
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    if (item.empty()) continue;
    const auto eq = item.find('=');
    const std::string key = item.substr(0, eq);
    auto it = fields.find(key);
    if (eq == std::string::npos || it == fields.end()) {
      std::vector<std::string> keys;
      for (const auto& [k, v] : fields) keys.push_back(k);
      fail("--loss '{}': expected KEY=VALUE with KEY one of {}, got '{}'", text, fmt::join(keys, ", "), item);
    }
    const std::string value = item.substr(eq + 1);
    size_t used = 0;
    double v = -1.0;
    try {
      v = std::stod(value, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used != value.size() || !(v >= 0.0) || !std::isfinite(v)) {
      fail("--loss {}: expected a non-negative number, got '{}'", key, value);
    }
    *it->second = v;
  }
  return w;
}

std::string LossWeights::describe() const {
  auto copy = *this;
  std::vector<std::string> parts;
  for (const auto& [k, v] : copy.fields()) parts.push_back(fmt::format("{}={}", k, *v));
  return fmt::format("{}", fmt::join(parts, ","));
}

void TrainOptions::validate() const {
  if (out.empty()) fail("--out: required (MODEL.json)");
  if (out.extension() != ".json") fail("--out {}: expected a file name ending in .json", out.string());
  if (steps < 1) fail("--steps: expected at least 1, got {}", steps);
  if (batch < 1 || batch > 64) fail("--batch: expected 1..64, got {}", batch);
  if (crop < 64 || crop > 1024) fail("--crop: expected 64..1024 px, got {}", crop);
  if (scale < 1 || crop / scale < 8) fail("--scale: expected 1..{} for --crop {}, got {}", crop / 8, crop, scale);
  if (!(lr > 0.0 && lr < 1.0)) fail("--lr: expected a value in (0, 1), got {}", lr);
  if (!(exposure_target > 0.05 && exposure_target < 0.95)) fail("--exposure-target: expected (0.05, 0.95), got {}", exposure_target);
  if (!(min_exposure > 0.0 && min_exposure <= max_exposure && max_exposure <= 1.0)) {
    fail("--pair-exposure: expected 0 < MIN <= MAX <= 1, got {} {}", min_exposure, max_exposure);
  }
  if (checkpoint_every < 1) fail("--checkpoint-every: expected at least 1, got {}", checkpoint_every);
}

namespace {

using Clock = std::chrono::steady_clock;

struct Nets {
  CurveGenerator g;
  Critic global{4, 16, 2};
  Critic local{3, 16};
  torch::optim::Adam opt_g, opt_d;
  Nets(double lr)
      : opt_g(g->parameters(), torch::optim::AdamOptions(lr).betas({0.5, 0.999})),
        opt_d(critic_parameters(), torch::optim::AdamOptions(lr).betas({0.5, 0.999})) {}
  std::vector<torch::Tensor> critic_parameters() {
    auto p = global->parameters();
    for (auto& q : local->parameters()) p.push_back(q);
    return p;
  }
};

std::filesystem::path sibling(const std::filesystem::path& model, const std::string& ext) {
  std::filesystem::path p = model;
  p.replace_extension(ext);
  return p;
}

void save_checkpoint(Nets& n, int64_t step, const std::filesystem::path& path) {
  torch::serialize::OutputArchive root, ag, agl, alo, aog, aod;
  n.g->save(ag);
  n.global->save(agl);
  n.local->save(alo);
  n.opt_g.save(aog);
  n.opt_d.save(aod);
  root.write("generator", ag);
  root.write("critic_global", agl);
  root.write("critic_local", alo);
  root.write("opt_g", aog);
  root.write("opt_d", aod);
  root.write("step", torch::tensor(step));
  const std::filesystem::path tmp = path.string() + ".tmp";
  root.save_to(tmp.string());
  std::filesystem::rename(tmp, path);
}

int64_t load_checkpoint(Nets& n, const std::filesystem::path& path) {
  if (!std::filesystem::is_regular_file(path)) fail("--resume: no checkpoint {} (written every --checkpoint-every steps)", path.string());
  try {
    torch::serialize::InputArchive root, ag, agl, alo, aog, aod;
    root.load_from(path.string());
    root.read("generator", ag);
    root.read("critic_global", agl);
    root.read("critic_local", alo);
    root.read("opt_g", aog);
    root.read("opt_d", aod);
    n.g->load(ag);
    n.global->load(agl);
    n.local->load(alo);
    n.opt_g.load(aog);
    n.opt_d.load(aod);
    torch::Tensor step;
    root.read("step", step);
    return step.item<int64_t>();
  } catch (const c10::Error& e) {
    fail("checkpoint {}: not a checkpoint of this model ({})", path.string(), e.what_without_backtrace());
  } catch (const std::exception& e) {
    fail("checkpoint {}: not a checkpoint of this model ({})", path.string(), e.what());
  }
}

// `count` random patch x patch crops of each image of a batch (positions from rng).
torch::Tensor random_patches(const torch::Tensor& images, int count, int patch, std::mt19937_64& rng) {
  using torch::indexing::Slice;
  std::vector<torch::Tensor> out;
  const int64_t h = images.size(2), w = images.size(3);
  for (int64_t i = 0; i < images.size(0); ++i) {
    for (int k = 0; k < count; ++k) {
      const int64_t y = std::uniform_int_distribution<int64_t>(0, h - patch)(rng);
      const int64_t x = std::uniform_int_distribution<int64_t>(0, w - patch)(rng);
      out.push_back(images.index({i, Slice(), Slice(y, y + patch), Slice(x, x + patch)}));
    }
  }
  return torch::stack(out);
}

using Losses = std::map<std::string, double>;

class LossLog {
 public:
  void add(const Losses& l) {
    for (const auto& [k, v] : l) sum_[k] += v;
    ++n_;
  }
  Losses mean() const {
    Losses m;
    for (const auto& [k, v] : sum_) m[k] = v / std::max(1, n_);
    return m;
  }
  void clear() {
    sum_.clear();
    n_ = 0;
  }
  int count() const { return n_; }

 private:
  Losses sum_;
  int n_ = 0;
};

std::string format_losses(const Losses& l) {
  std::string s;
  for (const auto& [k, v] : l) s += fmt::format(" {} {:.4f}", k, v);
  return s;
}

// One critic update and one generator update; the loss values for the log.
Losses train_step(Nets& n, const TrainOptions& o, const ImageSet& low, const ImageSet& normal, int64_t step) {
  using torch::indexing::Slice;
  const LossWeights& w = o.weights;
  auto rng = step_rng(o.seed, step);
  const int b = o.batch;
  const torch::Tensor x_low = random_crops(low, b, o.crop, rng);
  const NoisyPair pair = noisy_pairs(normal, b, o.crop, o.min_exposure, o.max_exposure, rng);
  const torch::Tensor real = random_crops(normal, b, o.crop, rng);
  const torch::Tensor input = torch::cat({x_low, pair.a, pair.b});
  const GeneratorOutput out = n.g->forward(input, o.scale);
  const torch::Tensor fake = out.image.index({Slice(0, 2 * b)});  // the low crops and one rendering
  const int patches = 4, patch = 32;
  Losses log;

  const bool adversarial = w.gan > 0.0 || w.local > 0.0;
  if (adversarial) {
    const torch::Tensor f = fake.detach();
    torch::Tensor d_loss = torch::zeros({});
    if (w.gan > 0.0) d_loss = d_loss + w.gan * relativistic_d_loss(n.global(real), n.global(f));
    if (w.local > 0.0) {
      d_loss = d_loss + w.local * lsgan_d_loss(n.local(random_patches(real, patches, patch, rng)),
                                               n.local(random_patches(f, patches, patch, rng)));
    }
    n.opt_d.zero_grad();
    d_loss.backward();
    n.opt_d.step();
    log["critic"] = d_loss.item<double>();
  }

  std::vector<std::pair<std::string, torch::Tensor>> terms;
  if (w.gan > 0.0) {
    const torch::Tensor c_real = n.global(real).detach();
    terms.emplace_back("gan", w.gan * relativistic_g_loss(c_real, n.global(fake)));
  }
  if (w.local > 0.0) terms.emplace_back("local", w.local * lsgan_g_loss(n.local(random_patches(fake, patches, patch, rng))));
  if (w.sfp > 0.0) terms.emplace_back("sfp", w.sfp * self_feature_loss(input.index({Slice(0, 2 * b)}), fake));
  if (w.exp > 0.0) terms.emplace_back("exp", w.exp * exposure_loss(out.image, o.exposure_target));
  if (w.spa > 0.0) terms.emplace_back("spa", w.spa * spatial_consistency_loss(input, out.image));
  if (w.col > 0.0) terms.emplace_back("col", w.col * color_constancy_loss(out.image));
  if (w.tv > 0.0) terms.emplace_back("tv", w.tv * smoothness_loss(out.curve));
  if (w.task > 0.0) {
    terms.emplace_back("task", w.task * task_loss(out.image.index({Slice(b, 2 * b)}), out.image.index({Slice(2 * b, 3 * b)})));
  }
  if (terms.empty()) fail("--loss: every weight is 0; nothing to train");
  torch::Tensor total = torch::zeros({});
  for (auto& [name, t] : terms) {
    total = total + t;
    log[name] = t.item<double>();
  }
  n.opt_g.zero_grad();
  total.backward();
  n.opt_g.step();
  log["total"] = total.item<double>();
  if (!std::isfinite(log["total"])) fail("training diverged at step {} (loss {}); try a lower --lr", step, log["total"]);
  return log;
}

std::string provenance(const TrainOptions& o, const ImageSet& low, const ImageSet& normal, int64_t steps) {
  nlohmann::json j;
  j["trained_with"] = "darkslam train-enhancer";
  j["command"] = o.command_line;
  j["steps"] = steps;
  j["seed"] = o.seed;
  j["loss_weights"] = o.weights.describe();
  j["low"] = low.sources;
  j["normal"] = normal.sources;
  j["inference_scale_at_640x480"] = o.scale * 640 / o.max_side;
  return j.dump();
}

}  // namespace

TrainReport train_enhancer(const TrainOptions& o) {
  o.validate();
  if (o.threads > 0) torch::set_num_threads(o.threads);
  torch::manual_seed(o.seed);
  const ImageSet low = load_image_set(o.low, "--low", o.max_side, o.max_per_source);
  const ImageSet normal = load_image_set(o.normal, "--normal", o.max_side, o.max_per_source);
  for (const auto& s : low.sources) spdlog::info("low:    {}", s);
  for (const auto& s : normal.sources) spdlog::info("normal: {}", s);
  spdlog::info("losses: {}", o.weights.describe());

  Nets n(o.lr);
  int64_t start = 0;
  const auto ckpt = sibling(o.out, ".ckpt");
  if (o.resume) {
    start = load_checkpoint(n, ckpt);
    spdlog::info("resumed from {} at step {}", ckpt.string(), start);
  } else if (!o.init.empty()) {
    import_weights(n.g, o.init);
    spdlog::info("generator initialized from {}", o.init.string());
  }

  TrainReport report;
  LossLog window;
  const auto t0 = Clock::now();
  for (int64_t step = start; step < o.steps; ++step) {
    window.add(train_step(n, o, low, normal, step));
    const int64_t done = step + 1;
    if (done % o.log_every == 0 || done == o.steps) {
      const double elapsed = std::chrono::duration<double>(Clock::now() - t0).count();
      const double per_step = elapsed / static_cast<double>(done - start);
      if (report.first_losses.empty()) report.first_losses = window.mean();
      report.last_losses = window.mean();
      spdlog::info("step {}/{}{}  ({:.2f} s/step, {:.1f} min left)", done, o.steps, format_losses(window.mean()), per_step,
                   per_step * static_cast<double>(o.steps - done) / 60.0);
      window.clear();
    }
    if (done % o.checkpoint_every == 0 || done == o.steps) save_checkpoint(n, done, ckpt);
  }
  if (report.first_losses.empty() && window.count() > 0) report.first_losses = window.mean();
  report.steps_done = o.steps - start;
  report.seconds = std::chrono::duration<double>(Clock::now() - t0).count();
  export_weights(n.g, o.out, provenance(o, low, normal, o.steps));
  spdlog::info("wrote {} ({} steps in {:.0f} s); checkpoint {}", o.out.string(), report.steps_done, report.seconds, ckpt.string());
  return report;
}

}  // namespace darkslam::train
