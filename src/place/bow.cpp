#include "place/bow.h"

#include <algorithm>
#include <cmath>

namespace darkslam::place {

BowVector BowVector::from_contributions(std::vector<Entry> contributions) {
  std::sort(contributions.begin(), contributions.end(),
            [](const Entry& a, const Entry& b) { return a.word < b.word; });
  BowVector out;
  out.entries_.reserve(contributions.size());
  double total = 0;
  for (size_t i = 0; i < contributions.size();) {
    const WordId word = contributions[i].word;
    double w = 0;
    for (; i < contributions.size() && contributions[i].word == word; ++i) w += contributions[i].weight;
    if (w > 0) {
      out.entries_.push_back({word, w});
      total += w;
    }
  }
  if (total > 0) {
    for (auto& e : out.entries_) e.weight /= total;
  }
  return out;
}

double BowVector::weight(WordId word) const {
  const auto it = std::lower_bound(entries_.begin(), entries_.end(), word,
                                   [](const Entry& e, WordId w) { return e.word < w; });
  return it != entries_.end() && it->word == word ? it->weight : 0.0;
}

double l1_score(const BowVector& a, const BowVector& b) {
  // Merge over the two sorted word lists; only common words contribute.
  double sum = 0;
  auto ia = a.begin(), ib = b.begin();
  while (ia != a.end() && ib != b.end()) {
    if (ia->word < ib->word) {
      ++ia;
    } else if (ib->word < ia->word) {
      ++ib;
    } else {
      const double va = ia->weight, vb = ib->weight;
      sum += std::abs(va - vb) - std::abs(va) - std::abs(vb);
      ++ia, ++ib;
    }
  }
  return -sum / 2.0;
}

}  // namespace darkslam::place
