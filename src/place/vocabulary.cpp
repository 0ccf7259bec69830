// Vocabulary queries: structure, quantization, bag-of-words transform, scoring.
#include "place/vocabulary.h"

#include <fmt/format.h>

#include <array>
#include <cmath>

#include "common/error.h"

namespace darkslam::place {

std::string to_string(Weighting weighting) {
  switch (weighting) {
    case Weighting::TfIdf: return "tf-idf";
    case Weighting::Tf: return "tf";
    case Weighting::Idf: return "idf";
    case Weighting::Binary: return "binary";
  }
  return fmt::format("weighting#{}", static_cast<uint32_t>(weighting));
}

std::string to_string(Scoring scoring) {
  switch (scoring) {
    case Scoring::L1: return "l1";
  }
  return fmt::format("scoring#{}", static_cast<uint32_t>(scoring));
}

Weighting parse_weighting(std::string_view text) {
  for (Weighting w : {Weighting::TfIdf, Weighting::Tf, Weighting::Idf, Weighting::Binary}) {
    if (text == to_string(w)) return w;
  }
  fail("unknown weighting '{}' (expected tf-idf, tf, idf or binary)", text);
}

Scoring parse_scoring(std::string_view text) {
  if (text == "l1") return Scoring::L1;
  fail("unknown scoring '{}' (expected l1)", text);
}

void VocabularyOptions::validate() const {
  if (k < 2 || k > 64) fail("vocabulary: k = {} (expected 2 .. 64)", k);
  if (depth < 1 || depth > 10) fail("vocabulary: depth = {} (expected 1 .. 10)", depth);
  if (max_iterations < 1) fail("vocabulary: max_iterations = {} (expected at least 1)", max_iterations);
  if (std::pow(static_cast<double>(k), depth) > 4.0e9) {
    fail("vocabulary: k^depth = {}^{} exceeds the 32-bit word ids", k, depth);
  }
  if (static_cast<uint32_t>(weighting) > static_cast<uint32_t>(Weighting::Binary)) {
    fail("vocabulary: unknown weighting code {}", static_cast<uint32_t>(weighting));
  }
  if (scoring != Scoring::L1) fail("vocabulary: unknown scoring code {}", static_cast<uint32_t>(scoring));
}

void Vocabulary::derive_structure(const std::string& what) {
  const size_t n = parent_.size();
  if (n == 0) fail("{}: the tree has no nodes", what);
  if (parent_[0] != kNoNode) fail("{}: node 0 is not the root", what);
  first_child_.assign(n, kNoNode);
  n_children_.assign(n, 0);
  node_depth_.assign(n, 0);
  for (size_t i = 1; i < n; ++i) {
    const NodeId p = parent_[i];
    if (p >= i) fail("{}: node {} has parent {} (parents precede their children)", what, i, p);
    // Children of a node are consecutive ids, and nodes come in breadth-first order.
    if (parent_[i - 1] != kNoNode && p < parent_[i - 1]) {
      fail("{}: node {} has parent {} after a sibling group of node {} (breadth-first order)", what, i, p,
           parent_[i - 1]);
    }
    if (first_child_[p] == kNoNode) first_child_[p] = static_cast<NodeId>(i);
    if (++n_children_[p] > k_) fail("{}: node {} has more than k = {} children", what, p, k_);
    node_depth_[i] = static_cast<uint8_t>(node_depth_[p] + 1);
    if (node_depth_[i] > depth_) fail("{}: node {} lies at depth {} below L = {}", what, i, node_depth_[i], depth_);
  }
  if (n > 1 && n_children_[0] == 0) fail("{}: the root has no children", what);
  word_of_node_.assign(n, kNoNode);
  node_of_word_.clear();
  for (size_t i = 0; i < n; ++i) {
    if (n_children_[i] == 0) {
      word_of_node_[i] = static_cast<WordId>(node_of_word_.size());
      node_of_word_.push_back(static_cast<NodeId>(i));
    }
  }
}

std::vector<size_t> Vocabulary::words_per_depth() const {
  std::vector<size_t> out(static_cast<size_t>(depth_) + 1, 0);
  for (NodeId node : node_of_word_) ++out[node_depth_[node]];
  return out;
}

WordLookup Vocabulary::lookup(const uint8_t* descriptor, int levels_up) const {
  std::array<int, 64> distance{};
  NodeId node = 0;
  std::array<NodeId, 16> path{};  // path[d] = node at depth d
  int d = 0;
  path[0] = 0;
  while (n_children_[node] != 0) {
    const NodeId first = first_child_[node];
    const int n = n_children_[node];
    feature::hamming256_many(descriptor, node_descriptor(first), static_cast<size_t>(n), kDescriptorBytes,
                             distance.data());
    int best = 0;
    for (int c = 1; c < n; ++c) {
      if (distance[static_cast<size_t>(c)] < distance[static_cast<size_t>(best)]) best = c;
    }
    node = first + static_cast<NodeId>(best);
    path[static_cast<size_t>(++d)] = node;
  }
  WordLookup out;
  out.word = word_of_node_[node];
  out.weight = word_weight_[out.word];
  out.node = path[static_cast<size_t>(std::max(0, d - std::max(0, levels_up)))];
  return out;
}

namespace {

void check_descriptors(const cv::Mat& descriptors) {
  if (descriptors.empty()) return;
  if (descriptors.type() != CV_8UC1 || descriptors.cols != Vocabulary::kDescriptorBytes) {
    fail("vocabulary: descriptors must be N x 32 CV_8U (got {} x {}, type {})", descriptors.rows, descriptors.cols,
         descriptors.type());
  }
}

}  // namespace

BowVector Vocabulary::transform(const cv::Mat& descriptors) const {
  BowVector bow;
  feature::FeatureGroups unused;
  transform(descriptors, 0, bow, unused);
  return bow;
}

void Vocabulary::transform(const cv::Mat& descriptors, int levels_up, BowVector& bow,
                           feature::FeatureGroups& features) const {
  check_descriptors(descriptors);
  features.clear();
  std::vector<BowVector::Entry> contributions;
  contributions.reserve(static_cast<size_t>(descriptors.rows));
  // DBoW2: tf weightings add the word weight once per feature, idf / binary once per word;
  // features of zero-weight words (stop words, present in every training image) are skipped.
  const bool per_feature = weighting_ == Weighting::TfIdf || weighting_ == Weighting::Tf;
  std::vector<uint8_t> seen;
  if (!per_feature) seen.assign(n_words(), 0);
  for (int i = 0; i < descriptors.rows; ++i) {
    const WordLookup w = lookup(descriptors.ptr<uint8_t>(i), levels_up);
    if (!(w.weight > 0)) continue;
    if (per_feature) {
      contributions.push_back({w.word, w.weight});
    } else if (!seen[w.word]) {
      seen[w.word] = 1;
      contributions.push_back({w.word, w.weight});
    }
    features[w.node].push_back(i);
  }
  bow = BowVector::from_contributions(std::move(contributions));
}

double Vocabulary::score(const BowVector& a, const BowVector& b) const {
  switch (scoring_) {
    case Scoring::L1: return l1_score(a, b);
  }
  fail("vocabulary: unsupported scoring {}", static_cast<uint32_t>(scoring_));
}

std::string Vocabulary::summary() const {
  std::string per_depth;
  const auto counts = words_per_depth();
  for (size_t d = 1; d < counts.size(); ++d) {
    per_depth += fmt::format("{}{}: {}", d > 1 ? ", " : "", d, counts[d]);
  }
  std::string out;
  out += fmt::format("k (branching)      {}\n", k_);
  out += fmt::format("L (depth)          {}\n", depth_);
  out += fmt::format("nodes              {}\n", n_nodes());
  out += fmt::format("words              {} (of at most {:.0f}; per depth {})\n", n_words(),
                     std::pow(static_cast<double>(k_), depth_), per_depth);
  out += fmt::format("weighting          {}\n", to_string(weighting_));
  out += fmt::format("scoring            {}\n", to_string(scoring_));
  out += fmt::format("descriptor         256-bit binary (ORB)\n");
  out += fmt::format("training images    {}\n", training_.images);
  out += fmt::format("training features  {}\n", training_.descriptors);
  out += fmt::format("seed               {}\n", training_.seed);
  out += fmt::format("max iterations     {}\n", training_.max_iterations);
  out += fmt::format("checksum (crc32)   {:08x}\n", checksum_);
  out += fmt::format("trained on         {}\n", training_.description.empty() ? "(no description)" : training_.description);
  return out;
}

}  // namespace darkslam::place
