#include "place/keyframe_database.h"

#include <algorithm>
#include <cmath>
#include <mutex>

#include "common/error.h"

namespace darkslam::place {

KeyframeDatabase::KeyframeDatabase(size_t n_words) : n_words_(n_words), inverted_(n_words) {}

void KeyframeDatabase::add(KeyframeId id, BowVector bow, feature::FeatureGroups features) {
  for (const auto& e : bow) {
    if (e.word >= n_words_) fail("keyframe database: keyframe {} has word {} (the vocabulary has {})", id, e.word, n_words_);
  }
  auto entry = std::make_shared<KeyframeEntry>(KeyframeEntry{id, std::move(bow), std::move(features)});
  std::unique_lock lock(mutex_);
  if (auto it = slot_of_.find(id); it != slot_of_.end()) {
    erase_locked(it->second);
    slot_of_.erase(it);
  }
  uint32_t slot;
  if (!free_slots_.empty()) {
    slot = free_slots_.back();
    free_slots_.pop_back();
  } else {
    slot = static_cast<uint32_t>(slots_.size());
    slots_.emplace_back();
  }
  for (const auto& e : entry->bow) inverted_[e.word].push_back({slot, e.weight});
  slots_[slot] = std::move(entry);
  slot_of_[id] = slot;
}

void KeyframeDatabase::erase_locked(uint32_t slot) {
  for (const auto& e : slots_[slot]->bow) {
    auto& list = inverted_[e.word];
    const auto it = std::find_if(list.begin(), list.end(), [&](const Posting& p) { return p.slot == slot; });
    if (it != list.end()) {
      *it = list.back();
      list.pop_back();
    }
  }
  slots_[slot].reset();
  free_slots_.push_back(slot);
}

bool KeyframeDatabase::erase(KeyframeId id) {
  std::unique_lock lock(mutex_);
  const auto it = slot_of_.find(id);
  if (it == slot_of_.end()) return false;
  erase_locked(it->second);
  slot_of_.erase(it);
  return true;
}

void KeyframeDatabase::clear() {
  std::unique_lock lock(mutex_);
  for (auto& list : inverted_) list.clear();
  slots_.clear();
  free_slots_.clear();
  slot_of_.clear();
}

size_t KeyframeDatabase::size() const {
  std::shared_lock lock(mutex_);
  return slot_of_.size();
}

bool KeyframeDatabase::contains(KeyframeId id) const {
  std::shared_lock lock(mutex_);
  return slot_of_.count(id) > 0;
}

std::shared_ptr<const KeyframeEntry> KeyframeDatabase::find(KeyframeId id) const {
  std::shared_lock lock(mutex_);
  const auto it = slot_of_.find(id);
  return it == slot_of_.end() ? nullptr : slots_[it->second];
}

std::vector<KeyframeId> KeyframeDatabase::ids() const {
  std::shared_lock lock(mutex_);
  std::vector<KeyframeId> out;
  out.reserve(slot_of_.size());
  for (const auto& [id, slot] : slot_of_) out.push_back(id);
  std::sort(out.begin(), out.end());
  return out;
}

std::vector<KeyframeId> KeyframeDatabase::keyframes_with_word(WordId word) const {
  std::shared_lock lock(mutex_);
  std::vector<KeyframeId> out;
  if (word >= n_words_) return out;
  for (const Posting& p : inverted_[word]) out.push_back(slots_[p.slot]->id);
  return out;
}

std::vector<Candidate> KeyframeDatabase::query(const BowVector& bow, size_t max_results,
                                               const QueryOptions& options) const {
  std::shared_lock lock(mutex_);
  // L1 score accumulated word by word, in the query's (ascending) word order so the sum is the
  // same whatever the order of the postings: -1/2 sum (|q - d| - |q| - |d|) over common words.
  struct Accumulator {
    double sum = 0;
    uint32_t common = 0;
  };
  std::vector<Accumulator> acc(slots_.size());
  for (const auto& e : bow) {
    if (e.word >= n_words_) continue;
    for (const Posting& p : inverted_[e.word]) {
      auto& a = acc[p.slot];
      a.sum += std::abs(e.weight - p.weight) - std::abs(e.weight) - std::abs(p.weight);
      ++a.common;
    }
  }
  std::vector<bool> skipped(slots_.size(), false);
  uint32_t max_common = 0;
  for (size_t s = 0; s < slots_.size(); ++s) {
    if (acc[s].common == 0) continue;
    if (options.skip && options.skip(slots_[s]->id)) {
      skipped[s] = true;
      continue;
    }
    max_common = std::max(max_common, acc[s].common);
  }
  const double min_common = options.min_common_words_ratio * max_common;
  std::vector<Candidate> out;
  for (size_t s = 0; s < slots_.size(); ++s) {
    if (acc[s].common == 0 || skipped[s] || acc[s].common < min_common) continue;
    const double score = -acc[s].sum / 2.0;
    if (score < options.min_score) continue;
    out.push_back({slots_[s]->id, score, acc[s].common});
  }
  auto better = [](const Candidate& a, const Candidate& b) { return a.score > b.score || (a.score == b.score && a.id < b.id); };
  if (max_results > 0 && out.size() > max_results) {
    std::partial_sort(out.begin(), out.begin() + static_cast<std::ptrdiff_t>(max_results), out.end(), better);
    out.resize(max_results);
  } else {
    std::sort(out.begin(), out.end(), better);
  }
  return out;
}

}  // namespace darkslam::place
