// The keyframe database on hand-made bag-of-words vectors.
#include <gtest/gtest.h>

#include <atomic>
#include <random>
#include <thread>

#include "common/error.h"
#include "place/keyframe_database.h"

using namespace darkslam;
using namespace darkslam::place;

namespace {

// A vector over `n` random distinct words of `n_words`, random weights.
BowVector random_bow(size_t n, size_t n_words, std::mt19937_64& rng) {
  std::uniform_int_distribution<WordId> word(0, static_cast<WordId>(n_words - 1));
  std::uniform_real_distribution<double> weight(0.1, 1.0);
  std::vector<BowVector::Entry> e;
  for (size_t i = 0; i < n; ++i) e.push_back({word(rng), weight(rng)});
  return BowVector::from_contributions(e);
}

// `base` with a fraction of its words replaced by others.
BowVector mutate(const BowVector& base, double fraction, size_t n_words, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(0, 1);
  std::uniform_int_distribution<WordId> word(0, static_cast<WordId>(n_words - 1));
  std::vector<BowVector::Entry> e;
  for (const auto& x : base) e.push_back({u(rng) < fraction ? word(rng) : x.word, x.weight});
  return BowVector::from_contributions(e);
}

}  // namespace

TEST(KeyframeDatabase, QueryFindsTheRightKeyframeFirstWithExactL1Scores) {
  std::mt19937_64 rng(31);
  const size_t n_words = 5000;
  KeyframeDatabase db(n_words);
  std::vector<BowVector> bows;
  for (KeyframeId id = 0; id < 200; ++id) {
    bows.push_back(random_bow(300, n_words, rng));
    db.add(1000 + id, bows.back());
  }
  EXPECT_EQ(db.size(), 200u);
  for (size_t i = 0; i < 200; i += 17) {
    const BowVector q = mutate(bows[i], 0.4, n_words, rng);
    const auto result = db.query(q, 5);
    ASSERT_EQ(result.size(), 5u);
    EXPECT_EQ(result[0].id, 1000 + i);
    for (size_t r = 0; r < result.size(); ++r) {
      EXPECT_NEAR(result[r].score, l1_score(q, bows[result[r].id - 1000]), 1e-12);
      if (r > 0) {
        EXPECT_GE(result[r - 1].score, result[r].score);
      }
    }
    EXPECT_GT(result[0].score, 2 * result[1].score);
  }
  // max_results 0: every keyframe sharing a word, in score order.
  const auto all = db.query(bows[3], 0);
  EXPECT_GT(all.size(), 100u);
  EXPECT_EQ(all[0].id, 1003u);
  EXPECT_NEAR(all[0].score, 1.0, 1e-12);
}

TEST(KeyframeDatabase, AddReplaceEraseKeepTheIndexesConsistent) {
  KeyframeDatabase db(10);
  const BowVector a = BowVector::from_contributions({{1, 1}, {2, 1}});
  const BowVector b = BowVector::from_contributions({{2, 1}, {3, 1}});
  const BowVector c = BowVector::from_contributions({{7, 1}});
  feature::FeatureGroups groups{{4, {0, 3}}, {9, {1}}};
  db.add(5, a, groups);
  db.add(6, b);
  db.add(7, c);
  ASSERT_NE(db.find(5), nullptr);
  EXPECT_EQ(db.find(5)->features, groups);
  EXPECT_EQ(db.find(5)->bow, a);
  EXPECT_EQ(db.find(99), nullptr);
  EXPECT_EQ(db.ids(), (std::vector<KeyframeId>{5, 6, 7}));
  auto with2 = db.keyframes_with_word(2);
  std::sort(with2.begin(), with2.end());
  EXPECT_EQ(with2, (std::vector<KeyframeId>{5, 6}));

  auto r = db.query(a, 10);
  ASSERT_EQ(r.size(), 2u);  // keyframe 7 shares no word
  EXPECT_EQ(r[0], (Candidate{5, 1.0, 2}));
  EXPECT_EQ(r[1].id, 6u);
  EXPECT_NEAR(r[1].score, 0.5, 1e-12);
  EXPECT_EQ(r[1].common_words, 1u);

  // Replacing 6 by a copy of c moves it out of word 2's and 3's lists.
  const auto old6 = db.find(6);
  db.add(6, c);
  EXPECT_EQ(db.size(), 3u);
  EXPECT_EQ(db.keyframes_with_word(3), std::vector<KeyframeId>{});
  EXPECT_EQ(old6->bow, b);  // handed-out entries stay valid
  EXPECT_EQ(db.query(a, 10).size(), 1u);

  EXPECT_TRUE(db.erase(5));
  EXPECT_FALSE(db.erase(5));
  EXPECT_FALSE(db.contains(5));
  EXPECT_TRUE(db.query(a, 10).empty());
  r = db.query(c, 10);
  ASSERT_EQ(r.size(), 2u);
  EXPECT_EQ(r[0].id, 6u);  // equal scores: lower id first
  EXPECT_EQ(r[1].id, 7u);

  db.add(8, a);  // reuses the freed slot
  EXPECT_EQ(db.query(a, 10).front().id, 8u);
  db.clear();
  EXPECT_EQ(db.size(), 0u);
  EXPECT_TRUE(db.query(c, 10).empty());
  EXPECT_THROW(db.add(1, BowVector::from_contributions({{10, 1}})), Error);
}

TEST(KeyframeDatabase, QueryOptionsFilterCandidates) {
  KeyframeDatabase db(10);
  db.add(1, BowVector::from_contributions({{1, 1}, {2, 1}, {3, 1}, {4, 1}}));
  db.add(2, BowVector::from_contributions({{1, 1}, {2, 1}, {3, 1}, {9, 1}}));
  db.add(3, BowVector::from_contributions({{1, 1}, {8, 1}, {9, 1}}));
  const BowVector q = BowVector::from_contributions({{1, 1}, {2, 1}, {3, 1}, {4, 1}});
  EXPECT_EQ(db.query(q, 0).size(), 3u);
  QueryOptions o;
  o.min_common_words_ratio = 0.7;  // best shares 4 words: at least 2.8 needed
  auto r = db.query(q, 0, o);
  ASSERT_EQ(r.size(), 2u);
  EXPECT_EQ(r[0].id, 1u);
  EXPECT_EQ(r[1].id, 2u);
  o.skip = [](KeyframeId id) { return id == 1; };  // the ratio then refers to keyframe 2's 3 words
  r = db.query(q, 0, o);
  ASSERT_EQ(r.size(), 1u);
  EXPECT_EQ(r[0].id, 2u);
  QueryOptions s;
  s.min_score = 0.5;
  r = db.query(q, 0, s);
  ASSERT_EQ(r.size(), 2u);  // 1.0 and 0.75; keyframe 3 scores 0.25
  EXPECT_EQ(db.query(q, 1).size(), 1u);
}

// Writers and readers at once: no lost entry, every query sees complete entries.
TEST(KeyframeDatabase, ConcurrentAddsAndQueriesAreSafe) {
  const size_t n_words = 2000;
  KeyframeDatabase db(n_words);
  std::atomic<bool> bad{false};
  std::vector<std::thread> threads;
  for (int t = 0; t < 3; ++t) {
    threads.emplace_back([&, t] {
      std::mt19937_64 rng(static_cast<uint64_t>(40 + t));
      for (KeyframeId i = 0; i < 150; ++i) {
        const BowVector bow = random_bow(100, n_words, rng);
        db.add(static_cast<KeyframeId>(t) * 1000 + i, bow);
        if (i % 3 == 0) db.erase(static_cast<KeyframeId>(t) * 1000 + i);
        const auto r = db.query(bow, 3);
        if (i % 3 != 0 && (r.empty() || r[0].score < 0.999)) bad = true;
      }
    });
  }
  for (auto& th : threads) th.join();
  EXPECT_FALSE(bad);
  EXPECT_EQ(db.size(), 3u * 100u);
}
