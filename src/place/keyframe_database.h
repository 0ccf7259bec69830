// A keyframe database for place recognition over bag-of-words vectors (DBoW2's Database:
// an inverted index word -> (keyframe, weight) for queries, and a direct index keyframe ->
// feature vector for guided matching). It knows nothing of maps: keyframes are opaque 64-bit
// ids, and relocalization / loop closing add their own checks (covisibility, geometry) on top.
//
// Thread safety: every member function may be called from any thread at any time. Writers
// (add, erase, clear) take an exclusive lock, readers (query, lookups) a shared one; entries
// are immutable once added, and lookups hand out shared pointers to them, which stay valid
// after the entry is erased.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <shared_mutex>
#include <unordered_map>
#include <vector>

#include "feature/matcher.h"
#include "place/bow.h"

namespace darkslam::place {

using KeyframeId = uint64_t;

// One stored keyframe: its bag of words and feature vector (the direct index).
struct KeyframeEntry {
  KeyframeId id = 0;
  BowVector bow;
  feature::FeatureGroups features;
};

struct Candidate {
  KeyframeId id = 0;
  double score = 0;           // L1 score against the query, in [0, 1]
  uint32_t common_words = 0;  // words the keyframe shares with the query
  bool operator==(const Candidate&) const = default;
};

struct QueryOptions {
  // Keyframes sharing fewer than this fraction of the best keyframe's number of common words
  // are not scored (ORB-SLAM2 uses 0.8 for relocalization and loop detection; 0 keeps all).
  double min_common_words_ratio = 0.0;
  // Candidates scoring below this are dropped.
  double min_score = 0.0;
  // Keyframes for which this returns true are ignored (e.g. the query's own covisible ones).
  std::function<bool(KeyframeId)> skip;
};

class KeyframeDatabase {
 public:
  // n_words: the vocabulary's word count; BoW vectors must use words below it.
  explicit KeyframeDatabase(size_t n_words);

  // Stores a keyframe, replacing any entry with the same id. Error for a word >= n_words.
  void add(KeyframeId id, BowVector bow, feature::FeatureGroups features = {});
  // Removes a keyframe; false when it was not there.
  bool erase(KeyframeId id);
  void clear();

  size_t size() const;
  bool contains(KeyframeId id) const;
  size_t n_words() const { return n_words_; }
  // The stored entry, or nullptr.
  std::shared_ptr<const KeyframeEntry> find(KeyframeId id) const;
  // Ids of every stored keyframe, ascending.
  std::vector<KeyframeId> ids() const;
  // Keyframes listed under `word` in the inverted index (any order).
  std::vector<KeyframeId> keyframes_with_word(WordId word) const;

  // The best max_results keyframes by L1 score against `bow` (DBoW2's Database::query with L1
  // scoring, computed from the inverted index alone): highest score first, ties by id
  // ascending. Keyframes without a common word are never returned. max_results 0: all.
  std::vector<Candidate> query(const BowVector& bow, size_t max_results, const QueryOptions& options = {}) const;

 private:
  struct Posting {
    uint32_t slot;  // dense index of the keyframe (reused after erase)
    double weight;  // its weight for the word
  };
  void erase_locked(uint32_t slot);

  size_t n_words_;
  mutable std::shared_mutex mutex_;
  std::vector<std::vector<Posting>> inverted_;                  // word -> postings
  std::vector<std::shared_ptr<const KeyframeEntry>> slots_;     // slot -> entry (nullptr when free)
  std::vector<uint32_t> free_slots_;
  std::unordered_map<KeyframeId, uint32_t> slot_of_;
};

}  // namespace darkslam::place
