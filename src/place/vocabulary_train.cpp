// Vocabulary training: hierarchical k-medians over binary descriptors (DBoW2's HKmeansStep),
// built breadth-first so that node ids, and therefore the file, do not depend on how the work
// is spread over threads.
#include <fmt/format.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <limits>
#include <mutex>
#include <numeric>

#include "common/error.h"
#include "place/vocabulary.h"

namespace darkslam::place {

namespace {

constexpr size_t kBytes = Vocabulary::kDescriptorBytes;

// splitmix64 (Steele, Lea & Flood 2014): a small, fully specified generator, so the seeding is
// the same with every standard library.
class Rng {
 public:
  explicit Rng(uint64_t seed) : state_(seed) {}
  uint64_t next() {
    uint64_t z = (state_ += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  // Uniform in [0, n), n > 0 (modulo bias below 2^-40 for the sizes used here).
  uint64_t below(uint64_t n) { return next() % n; }

 private:
  uint64_t state_;
};

// The generator of one node: depends only on the training seed and the node id.
uint64_t node_seed(uint64_t seed, NodeId node) {
  Rng mix(seed ^ (0xD1B54A32D192ED03ull * (uint64_t{node} + 1)));
  return mix.next();
}

// Byte v -> eight byte lanes holding its bits (lane j = bit j), for counting bits by addition.
constexpr std::array<uint64_t, 256> make_expand_table() {
  std::array<uint64_t, 256> t{};
  for (uint64_t v = 0; v < 256; ++v) {
    for (uint64_t j = 0; j < 8; ++j) t[v] |= ((v >> j) & 1u) << (8 * j);
  }
  return t;
}
constexpr std::array<uint64_t, 256> kExpand = make_expand_table();

// Per-bit counts of a set of descriptors, accumulated eight bits per 64-bit addition (byte
// lanes, flushed before they can overflow).
class BitCounter {
 public:
  void add(const uint8_t* d) {
    for (size_t b = 0; b < kBytes; ++b) lanes_[b] += kExpand[d[b]];
    ++total_;
    if (++pending_ == 255) flush();
  }
  // Bitwise majority: bit set where more than half of the descriptors have it (DBoW2's
  // "mean" of binary descriptors; ties give 0).
  void majority(uint8_t* out) {
    flush();
    for (size_t b = 0; b < kBytes; ++b) {
      uint8_t byte = 0;
      for (size_t j = 0; j < 8; ++j) {
        if (2 * counts_[b * 8 + j] > total_) byte = static_cast<uint8_t>(byte | (1u << j));
      }
      out[b] = byte;
    }
  }
  uint32_t total() const { return total_; }

 private:
  void flush() {
    for (size_t b = 0; b < kBytes; ++b) {
      for (size_t j = 0; j < 8; ++j) counts_[b * 8 + j] += static_cast<uint32_t>((lanes_[b] >> (8 * j)) & 0xFFu);
      lanes_[b] = 0;
    }
    pending_ = 0;
  }
  std::array<uint64_t, kBytes> lanes_{};
  std::array<uint32_t, 8 * kBytes> counts_{};
  uint32_t total_ = 0;
  int pending_ = 0;
};

struct Cluster {
  std::array<uint8_t, kBytes> centre{};
  std::vector<uint32_t> members;  // indices into the training descriptors, ascending
};

// Index of the smallest of n distances (the first one on ties).
int argmin(const int* d, int n) {
  int best = 0;
  for (int c = 1; c < n; ++c) {
    if (d[c] < d[best]) best = c;
  }
  return best;
}

// One k-medians step on the descriptors of a node. Returns the clusters in seeding order,
// empty ones removed; a single cluster means the node cannot be split (all descriptors equal).
std::vector<Cluster> split(const uint8_t* data, const std::vector<uint32_t>& members, int k, int max_iterations,
                           uint64_t seed) {
  const size_t n = members.size();
  // The node's descriptors side by side, for the batched distance kernel.
  std::vector<uint8_t> local(n * kBytes);
  for (size_t i = 0; i < n; ++i) std::memcpy(&local[i * kBytes], data + size_t{members[i]} * kBytes, kBytes);
  auto row = [&](size_t i) { return &local[i * kBytes]; };

  std::vector<Cluster> out;
  if (n <= static_cast<size_t>(k)) {
    // DBoW2's trivial case: every distinct descriptor is a cluster of its own.
    for (size_t i = 0; i < n; ++i) {
      auto it = std::find_if(out.begin(), out.end(),
                             [&](const Cluster& c) { return std::memcmp(c.centre.data(), row(i), kBytes) == 0; });
      if (it == out.end()) {
        out.emplace_back();
        std::memcpy(out.back().centre.data(), row(i), kBytes);
        it = out.end() - 1;
      }
      it->members.push_back(members[i]);
    }
    return out;
  }

  // Greedy k-means++ (Arthur & Vassilvitskii 2007, with 2 + ln k candidates per centre): a
  // candidate is drawn with probability proportional to D(x)^2, the squared distance to the
  // nearest centre so far, and the one that lowers the total potential most is kept.
  Rng rng(seed);
  std::vector<uint8_t> centres;
  centres.reserve(static_cast<size_t>(k) * kBytes);
  auto add_centre = [&](size_t i) { centres.insert(centres.end(), row(i), row(i) + kBytes); };
  std::vector<int> nearest(n), candidate_d(n), best_d(n);
  const size_t first = static_cast<size_t>(rng.below(n));
  add_centre(first);
  feature::hamming256_many(row(first), local.data(), n, kBytes, nearest.data());
  const int trials = 2 + static_cast<int>(std::log(static_cast<double>(k)));
  for (int c = 1; c < k; ++c) {
    uint64_t potential = 0;
    for (int d : nearest) potential += static_cast<uint64_t>(d) * static_cast<uint64_t>(d);
    if (potential == 0) break;  // every descriptor equals a centre
    uint64_t best_potential = std::numeric_limits<uint64_t>::max();
    size_t best = 0;
    for (int t = 0; t < trials; ++t) {
      const uint64_t r = rng.below(potential);
      uint64_t cumulative = 0;
      size_t pick = n - 1;
      for (size_t i = 0; i < n; ++i) {
        cumulative += static_cast<uint64_t>(nearest[i]) * static_cast<uint64_t>(nearest[i]);
        if (cumulative > r) {
          pick = i;
          break;
        }
      }
      feature::hamming256_many(row(pick), local.data(), n, kBytes, candidate_d.data());
      uint64_t p = 0;
      for (size_t i = 0; i < n; ++i) {
        const uint64_t d = static_cast<uint64_t>(std::min(nearest[i], candidate_d[i]));
        p += d * d;
      }
      if (p < best_potential) {
        best_potential = p;
        best = pick;
        best_d.swap(candidate_d);
      }
    }
    add_centre(best);
    for (size_t i = 0; i < n; ++i) nearest[i] = std::min(nearest[i], best_d[i]);
  }
  const int n_centres = static_cast<int>(centres.size() / kBytes);

  // Lloyd iterations with medians: assign to the nearest centre, then move every centre to the
  // bitwise majority of its members, until no assignment changes. The loop ends on an
  // assignment, so the result puts every descriptor in the cluster of its nearest final centre
  // (which is what quantization later follows).
  std::vector<uint8_t> label(n, 0);
  std::array<int, 64> d{};
  auto assign = [&]() {
    size_t changed = 0;
    for (size_t i = 0; i < n; ++i) {
      feature::hamming256_many(row(i), centres.data(), static_cast<size_t>(n_centres), kBytes, d.data());
      const auto l = static_cast<uint8_t>(argmin(d.data(), n_centres));
      if (l != label[i]) ++changed;
      label[i] = l;
    }
    return changed;
  };
  assign();
  for (int it = 0; it < max_iterations; ++it) {
    std::vector<BitCounter> counters(static_cast<size_t>(n_centres));
    for (size_t i = 0; i < n; ++i) counters[label[i]].add(row(i));
    for (int c = 0; c < n_centres; ++c) {
      // An empty cluster keeps its centre (it may win members back).
      if (counters[static_cast<size_t>(c)].total() > 0) {
        counters[static_cast<size_t>(c)].majority(&centres[static_cast<size_t>(c) * kBytes]);
      }
    }
    if (assign() == 0) break;
  }

  out.resize(static_cast<size_t>(n_centres));
  for (int c = 0; c < n_centres; ++c) {
    std::memcpy(out[static_cast<size_t>(c)].centre.data(), &centres[static_cast<size_t>(c) * kBytes], kBytes);
  }
  for (size_t i = 0; i < n; ++i) out[label[i]].members.push_back(members[i]);
  out.erase(std::remove_if(out.begin(), out.end(), [](const Cluster& c) { return c.members.empty(); }), out.end());
  return out;
}

}  // namespace

class VocabularyBuilder {
 public:
  static Vocabulary train(const std::vector<cv::Mat>& images, const VocabularyOptions& options,
                          const TrainingProgress& progress);
};

Vocabulary Vocabulary::train(const std::vector<cv::Mat>& image_descriptors, const VocabularyOptions& options,
                             const TrainingProgress& progress) {
  return VocabularyBuilder::train(image_descriptors, options, progress);
}

Vocabulary VocabularyBuilder::train(const std::vector<cv::Mat>& images, const VocabularyOptions& options,
                                    const TrainingProgress& progress) {
  options.validate();
  size_t total = 0;
  for (size_t i = 0; i < images.size(); ++i) {
    const cv::Mat& m = images[i];
    if (m.empty()) continue;
    if (m.type() != CV_8UC1 || m.cols != static_cast<int>(kBytes)) {
      fail("vocabulary training: descriptors of image {} are {} x {} of type {} (expected N x 32 CV_8U)", i, m.rows,
           m.cols, m.type());
    }
    total += static_cast<size_t>(m.rows);
  }
  if (total == 0) fail("vocabulary training: no descriptors in {} images", images.size());
  if (total > std::numeric_limits<uint32_t>::max()) fail("vocabulary training: {} descriptors (at most 2^32)", total);

  std::vector<uint8_t> data;
  data.reserve(total * kBytes);
  for (const cv::Mat& m : images) {
    for (int r = 0; r < m.rows; ++r) data.insert(data.end(), m.ptr<uint8_t>(r), m.ptr<uint8_t>(r) + kBytes);
  }

  Vocabulary v;
  v.k_ = options.k;
  v.depth_ = options.depth;
  v.weighting_ = options.weighting;
  v.scoring_ = options.scoring;
  v.training_ = {images.size(), total, options.seed, options.max_iterations, options.description};
  v.parent_.push_back(Vocabulary::kNoNode);
  v.descriptors_.assign(kBytes, 0);

  std::mutex progress_mutex;
  auto report = [&](const std::string& stage, size_t done, size_t of) {
    if (!progress) return;
    std::lock_guard lock(progress_mutex);
    progress(stage, done, of);
  };

  struct Item {
    NodeId node;
    std::vector<uint32_t> members;
  };
  std::vector<Item> items(1);
  items[0].node = 0;
  items[0].members.resize(total);
  std::iota(items[0].members.begin(), items[0].members.end(), 0u);

  for (int level = 1; level <= options.depth && !items.empty(); ++level) {
    const std::string stage = fmt::format("clustering level {}/{}", level, options.depth);
    size_t level_total = 0;
    for (const Item& item : items) level_total += item.members.size();
    std::vector<std::vector<Cluster>> results(items.size());
    size_t done = 0;
    auto work = [&](size_t i) {
      results[i] = split(data.data(), items[i].members, options.k, options.max_iterations,
                         node_seed(options.seed, items[i].node));
      std::lock_guard lock(progress_mutex);
      done += items[i].members.size();
      if (progress) progress(stage, done, level_total);
    };
    if (options.parallel) {
      tbb::parallel_for(size_t{0}, items.size(), work);
    } else {
      for (size_t i = 0; i < items.size(); ++i) work(i);
    }
    // Children get their ids in the order of their parents: breadth-first, deterministic.
    std::vector<Item> next;
    for (size_t i = 0; i < items.size(); ++i) {
      if (results[i].size() < 2) continue;  // all descriptors equal: the node stays a word
      for (Cluster& c : results[i]) {
        const auto id = static_cast<NodeId>(v.parent_.size());
        v.parent_.push_back(items[i].node);
        v.descriptors_.insert(v.descriptors_.end(), c.centre.begin(), c.centre.end());
        if (level < options.depth && c.members.size() > 1) next.push_back({id, std::move(c.members)});
      }
    }
    items = std::move(next);
  }
  v.derive_structure("vocabulary training");

  // Word weights from the training images quantized by the finished tree (DBoW2's
  // setNodeWeights): idf = ln(N / n_i). A word no image reaches is weighted as if one did.
  v.word_weight_.assign(v.n_words(), 0.0);
  std::vector<std::vector<WordId>> words(images.size());
  auto quantize = [&](size_t i) {
    const cv::Mat& m = images[i];
    auto& w = words[i];
    w.reserve(static_cast<size_t>(m.rows));
    for (int r = 0; r < m.rows; ++r) w.push_back(v.lookup(m.ptr<uint8_t>(r)).word);
    std::sort(w.begin(), w.end());
    w.erase(std::unique(w.begin(), w.end()), w.end());
  };
  if (options.parallel) {
    tbb::parallel_for(size_t{0}, images.size(), quantize);
  } else {
    for (size_t i = 0; i < images.size(); ++i) quantize(i);
  }
  report("weights", images.size(), images.size());
  std::vector<uint64_t> documents(v.n_words(), 0);
  for (const auto& w : words) {
    for (WordId id : w) ++documents[id];
  }
  const bool idf = options.weighting == Weighting::TfIdf || options.weighting == Weighting::Idf;
  for (size_t w = 0; w < v.n_words(); ++w) {
    v.word_weight_[w] = idf ? std::log(static_cast<double>(images.size()) /
                                       static_cast<double>(std::max<uint64_t>(documents[w], 1)))
                            : 1.0;
  }
  v.checksum_ = Vocabulary::stored_checksum(v.serialize());
  return v;
}

}  // namespace darkslam::place
