// A hierarchical k-medians vocabulary tree for 256-bit binary descriptors (ORB), in the design
// of DBoW2 (Galvez-Lopez & Tardos, "Bags of Binary Words for Fast Place Recognition in Image
// Sequences", T-RO 2012), written anew:
//
//   - the tree has branching factor k and depth L (the root at depth 0, words at depth <= L);
//   - each node's training descriptors are split by k-medians: k-means++ seeding (the greedy
//     variant with 2 + ln k candidates per centre, as scikit-learn, for stable seeds), then
//     Lloyd iterations with the bitwise majority of a cluster as its centre, Hamming distance;
//   - the leaves are the words; a word's weight is its inverse document frequency
//     idf = ln(N / n_i) over the N training images (n_i of them contain the word);
//   - a descriptor is quantized by descending from the root to the nearest child (Hamming
//     distance, ties to the lower node id) until a leaf;
//   - an image becomes a TF-IDF bag-of-words vector (L1-normalized) and a feature vector (the
//     feature indices under each node `levels_up` levels above the words, DBoW2's
//     FeatureVector) that feature::match_by_groups takes as it is.
//
// Files: a versioned binary format (see vocabulary_file.cpp) written atomically, checked by a
// CRC-32 on load. A Vocabulary is immutable once built or loaded, so any number of threads may
// use one at the same time.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <opencv2/core.hpp>

#include "feature/matcher.h"
#include "place/bow.h"

namespace darkslam::place {

// Word weighting (DBoW2's WeightingType; the numbers are the file's codes).
enum class Weighting : uint32_t {
  TfIdf = 0,  // term frequency x inverse document frequency (the default, ORB-SLAM2's)
  Tf = 1,     // term frequency
  Idf = 2,    // inverse document frequency, once per word present
  Binary = 3  // 1 for every word present
};
// Score between two bag-of-words vectors (DBoW2's ScoringType; only L1 so far).
enum class Scoring : uint32_t { L1 = 0 };

std::string to_string(Weighting weighting);
std::string to_string(Scoring scoring);
// "tf-idf", "tf", "idf", "binary" / "l1"; Error listing the choices otherwise.
Weighting parse_weighting(std::string_view text);
Scoring parse_scoring(std::string_view text);

struct VocabularyOptions {
  int k = 10;     // branching factor, 2..64
  int depth = 5;  // L: levels below the root, 1..10
  Weighting weighting = Weighting::TfIdf;
  Scoring scoring = Scoring::L1;
  uint64_t seed = 1;         // k-means++ seeding; the same seed and data give the same tree
  int max_iterations = 30;   // Lloyd iterations per node; stops earlier once assignments settle
  bool parallel = true;      // nodes of a level clustered concurrently (TBB); the result is the same
  std::string description;   // free text kept in the file: images, extractor, command

  // Error naming the bad field.
  void validate() const;
};

// How a vocabulary was made, as stored in its file.
struct TrainingInfo {
  uint64_t images = 0;       // N of the idf weights
  uint64_t descriptors = 0;  // descriptors clustered
  uint64_t seed = 0;
  int max_iterations = 0;
  std::string description;
};

// Called during training with a stage name ("clustering level 3/5", "weights"), work done and
// total; from the training's worker threads, one call at a time.
using TrainingProgress = std::function<void(const std::string& stage, size_t done, size_t total)>;

// One descriptor quantized by the tree.
struct WordLookup {
  WordId word = 0;
  double weight = 0;  // the word's weight (idf, or 1 for tf / binary weighting)
  NodeId node = 0;    // the ancestor `levels_up` levels above the word (the word itself for 0;
                      // the root when levels_up >= the word's depth)
};

class Vocabulary {
 public:
  static constexpr int kDescriptorBytes = 32;
  static constexpr NodeId kNoNode = 0xFFFFFFFFu;

  // Clusters the descriptors of a set of training images (each N x 32 CV_8U; empty images are
  // allowed but count as documents). Error for invalid options, a wrong descriptor type, or
  // no descriptors at all.
  static Vocabulary train(const std::vector<cv::Mat>& image_descriptors, const VocabularyOptions& options,
                          const TrainingProgress& progress = {});

  // Reads a file written by save(). Error naming the file and the problem for a missing,
  // foreign, truncated or corrupt file or an unsupported version.
  static Vocabulary load(const std::filesystem::path& file);
  // Writes atomically (temporary file + rename). Error naming the file on failure.
  void save(const std::filesystem::path& file) const;
  // The bytes save() writes.
  std::vector<uint8_t> serialize() const;
  // Parses the bytes of a file; `name` is used in error messages.
  static Vocabulary deserialize(std::span<const uint8_t> bytes, const std::string& name);

  int k() const { return k_; }
  int depth() const { return depth_; }
  Weighting weighting() const { return weighting_; }
  Scoring scoring() const { return scoring_; }
  const TrainingInfo& training() const { return training_; }
  // CRC-32 of the file's payload: identifies the vocabulary (e.g. in a saved map).
  uint32_t checksum() const { return checksum_; }

  size_t n_nodes() const { return parent_.size(); }
  size_t n_words() const { return node_of_word_.size(); }
  NodeId parent(NodeId node) const { return parent_[node]; }
  // Children of `node` are the consecutive ids first_child .. first_child + n_children - 1.
  NodeId first_child(NodeId node) const { return first_child_[node]; }
  int n_children(NodeId node) const { return n_children_[node]; }
  bool is_leaf(NodeId node) const { return n_children_[node] == 0; }
  int node_depth(NodeId node) const { return node_depth_[node]; }
  // Cluster centre of a node (32 bytes; zeros for the root).
  const uint8_t* node_descriptor(NodeId node) const { return &descriptors_[size_t{node} * kDescriptorBytes]; }
  NodeId word_node(WordId word) const { return node_of_word_[word]; }
  WordId node_word(NodeId node) const { return word_of_node_[node]; }  // kNoNode for inner nodes
  double word_weight(WordId word) const { return word_weight_[word]; }
  // Leaves per depth (index 0 .. L), for reports.
  std::vector<size_t> words_per_depth() const;

  // Quantizes one 32-byte descriptor.
  WordLookup lookup(const uint8_t* descriptor, int levels_up = 0) const;
  // The bag-of-words vector of an image's descriptors (N x 32 CV_8U; Error otherwise).
  BowVector transform(const cv::Mat& descriptors) const;
  // The same, and the feature vector: for every feature that enters the bag of words, its index
  // under the node `levels_up` levels above its word (DBoW2's transform with levelsup;
  // ORB-SLAM2 groups at depth 2, i.e. levels_up = depth() - 2). Index lists ascend.
  void transform(const cv::Mat& descriptors, int levels_up, BowVector& bow, feature::FeatureGroups& features) const;
  // Similarity by this vocabulary's scoring, in [0, 1].
  double score(const BowVector& a, const BowVector& b) const;

  // Several lines: k, L, nodes, words (and per depth), weighting, scoring, training, checksum.
  std::string summary() const;

 private:
  Vocabulary() = default;
  // The CRC-32 trailer of serialized bytes.
  static uint32_t stored_checksum(std::span<const uint8_t> bytes);
  // Fills first_child_, n_children_, node_depth_, the word maps from parent_, and checks that
  // children are consecutive and no node is deeper than L; Error(`what`) on violations.
  void derive_structure(const std::string& what);

  int k_ = 0;
  int depth_ = 0;
  Weighting weighting_ = Weighting::TfIdf;
  Scoring scoring_ = Scoring::L1;
  TrainingInfo training_;
  uint32_t checksum_ = 0;

  std::vector<NodeId> parent_;         // kNoNode for the root
  std::vector<uint8_t> descriptors_;   // n_nodes x 32
  std::vector<NodeId> first_child_;
  std::vector<uint8_t> n_children_;
  std::vector<uint8_t> node_depth_;
  std::vector<WordId> word_of_node_;
  std::vector<NodeId> node_of_word_;
  std::vector<double> word_weight_;

  friend class VocabularyBuilder;
};

}  // namespace darkslam::place
