// Bag-of-words vectors of a vocabulary tree (DBoW2's BowVector, Galvez-Lopez & Tardos 2012)
// and their similarity score.
#pragma once

#include <cstddef>
#include <cstdint>
#include <utility>
#include <vector>

namespace darkslam::place {

using WordId = uint32_t;  // leaf of the vocabulary tree, 0 .. n_words - 1
using NodeId = uint32_t;  // any node of the tree, root = 0 (feature vectors use these)

// Word id -> weight, sorted by word id without repeats, every weight > 0, weights summing to 1
// (L1-normalized). Empty for an image without (weighted) features.
class BowVector {
 public:
  struct Entry {
    WordId word = 0;
    double weight = 0;
    bool operator==(const Entry&) const = default;
  };

  BowVector() = default;
  // From (word, weight) contributions in any order: equal words are summed, entries with a
  // weight <= 0 dropped, the rest normalized to unit L1 norm.
  static BowVector from_contributions(std::vector<Entry> contributions);

  const std::vector<Entry>& entries() const { return entries_; }
  auto begin() const { return entries_.begin(); }
  auto end() const { return entries_.end(); }
  size_t size() const { return entries_.size(); }
  bool empty() const { return entries_.empty(); }
  // Weight of `word`, 0 when absent (binary search).
  double weight(WordId word) const;

  bool operator==(const BowVector&) const = default;

 private:
  std::vector<Entry> entries_;
};

// DBoW2's L1 score of two L1-normalized vectors (Galvez-Lopez & Tardos 2012, Eq. 2):
//   s(v, w) = 1 - 1/2 |v - w|_1 = -1/2 sum_{i: v_i != 0, w_i != 0} (|v_i - w_i| - |v_i| - |w_i|),
// in [0, 1]: 1 for equal vectors, 0 for vectors without a common word.
double l1_score(const BowVector& a, const BowVector& b);

}  // namespace darkslam::place
