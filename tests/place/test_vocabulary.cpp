// The vocabulary tree on synthetic descriptors with known structure.
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <set>

#include "common/error.h"
#include "feature/matcher.h"
#include "place/vocabulary.h"
#include "place_test_data.h"

using namespace darkslam;
using namespace darkslam::place;

namespace {

VocabularyOptions small(int k, int depth, uint64_t seed = 3) {
  VocabularyOptions o;
  o.k = k;
  o.depth = depth;
  o.seed = seed;
  return o;
}

// Splits the rows of a descriptor matrix into `n` images round-robin.
std::vector<cv::Mat> as_images(const cv::Mat& d, int n) {
  std::vector<std::vector<cv::Mat>> rows(static_cast<size_t>(n));
  for (int r = 0; r < d.rows; ++r) rows[static_cast<size_t>(r % n)].push_back(d.row(r));
  std::vector<cv::Mat> out;
  for (auto& r : rows) {
    cv::Mat m;
    cv::vconcat(r, m);
    out.push_back(m);
  }
  return out;
}

// Every cluster's members quantize to one word, and different clusters to different words.
void expect_one_word_per_cluster(const Vocabulary& v, const test::ClusteredSet& s) {
  std::map<int, std::set<WordId>> words_of_cluster;
  std::map<WordId, std::set<int>> clusters_of_word;
  for (int r = 0; r < s.descriptors.rows; ++r) {
    const WordId w = v.lookup(s.descriptors.ptr<uint8_t>(r)).word;
    words_of_cluster[s.cluster_of[static_cast<size_t>(r)]].insert(w);
    clusters_of_word[w].insert(s.cluster_of[static_cast<size_t>(r)]);
  }
  for (const auto& [c, words] : words_of_cluster) EXPECT_EQ(words.size(), 1u) << "cluster " << c;
  for (const auto& [w, clusters] : clusters_of_word) EXPECT_EQ(clusters.size(), 1u) << "word " << w;
  EXPECT_EQ(clusters_of_word.size(), static_cast<size_t>(s.centres.rows));
}

}  // namespace

// Ten well-separated clusters (random centres ~128 bits apart, members within 6 bits of theirs)
// and a one-level tree with k = 10: each cluster becomes one word.
TEST(VocabularyTraining, EachClusterOfAFlatSetMapsToOneWord) {
  std::mt19937_64 rng(11);
  const auto set = test::clustered(test::random_rows(10, rng), 40, 6, rng);
  const Vocabulary v = Vocabulary::train(as_images(set.descriptors, 8), small(10, 1));
  EXPECT_EQ(v.n_words(), 10u);
  EXPECT_EQ(v.n_nodes(), 11u);
  expect_one_word_per_cluster(v, set);
  // The centres are the clusters' medians: within the members' spread of the true centre.
  for (int c = 0; c < 10; ++c) {
    const WordId w = v.lookup(set.centres.ptr<uint8_t>(c)).word;
    EXPECT_LE(feature::hamming256(v.node_descriptor(v.word_node(w)), set.centres.ptr<uint8_t>(c)), 2);
  }
}

// A two-level hierarchy: 10 groups of 10 clusters (clusters 12 bits from their group centre,
// members 1 bit from their cluster centre); k = 10, L = 2 recovers all 100 clusters.
TEST(VocabularyTraining, EachClusterOfAHierarchyMapsToOneWord) {
  std::mt19937_64 rng(12);
  const cv::Mat groups = test::random_rows(10, rng);
  std::vector<cv::Mat> centres;
  for (int g = 0; g < 10; ++g) {
    for (int c = 0; c < 10; ++c) centres.push_back(test::perturbed(groups.row(g), 12, rng));
  }
  cv::Mat all;
  cv::vconcat(centres, all);
  const auto set = test::clustered(all, 20, 1, rng);
  const Vocabulary v = Vocabulary::train(as_images(set.descriptors, 10), small(10, 2));
  EXPECT_EQ(v.n_words(), 100u);
  expect_one_word_per_cluster(v, set);
  // Clusters of one group share their depth-1 ancestor.
  for (int g = 0; g < 10; ++g) {
    std::set<NodeId> parents;
    for (int r = 0; r < set.descriptors.rows; ++r) {
      if (set.cluster_of[static_cast<size_t>(r)] / 10 == g) parents.insert(v.lookup(set.descriptors.ptr<uint8_t>(r), 1).node);
    }
    EXPECT_EQ(parents.size(), 1u) << "group " << g;
  }
}

// With room for every descriptor (300 distinct ones, k = 10, L = 4), each becomes a word of its
// own, and quantizing a training descriptor finds exactly its leaf (the descent follows the
// training assignment).
TEST(VocabularyTraining, TrainingDescriptorLandsOnItsOwnLeaf) {
  std::mt19937_64 rng(13);
  const cv::Mat d = test::random_rows(300, rng);
  const Vocabulary v = Vocabulary::train(as_images(d, 5), small(10, 4));
  EXPECT_EQ(v.n_words(), 300u);
  std::set<WordId> words;
  for (int r = 0; r < d.rows; ++r) {
    const WordLookup w = v.lookup(d.ptr<uint8_t>(r));
    EXPECT_EQ(feature::hamming256(v.node_descriptor(v.word_node(w.word)), d.ptr<uint8_t>(r)), 0) << "row " << r;
    words.insert(w.word);
  }
  EXPECT_EQ(words.size(), 300u);
}

TEST(VocabularyTraining, TreeIsWellFormed) {
  std::mt19937_64 rng(14);
  const cv::Mat d = test::random_rows(3000, rng);
  const Vocabulary v = Vocabulary::train(as_images(d, 30), small(6, 3));
  EXPECT_EQ(v.k(), 6);
  EXPECT_EQ(v.depth(), 3);
  EXPECT_EQ(v.training().images, 30u);
  EXPECT_EQ(v.training().descriptors, 3000u);
  EXPECT_EQ(v.parent(0), Vocabulary::kNoNode);
  size_t leaves = 0;
  for (NodeId n = 0; n < v.n_nodes(); ++n) {
    EXPECT_LE(v.n_children(n), 6);
    EXPECT_LE(v.node_depth(n), 3);
    for (int c = 0; c < v.n_children(n); ++c) EXPECT_EQ(v.parent(v.first_child(n) + static_cast<NodeId>(c)), n);
    if (v.is_leaf(n)) {
      EXPECT_EQ(v.word_node(v.node_word(n)), n);
      ++leaves;
    } else {
      EXPECT_EQ(v.node_word(n), Vocabulary::kNoNode);
    }
  }
  EXPECT_EQ(leaves, v.n_words());
  // 3000 random descriptors fill a 6^3 = 216-word tree completely.
  EXPECT_EQ(v.n_words(), 216u);
  EXPECT_EQ(v.words_per_depth().back(), 216u);
}

// Same seed and data: the same bytes, with or without threads; another seed: another tree.
TEST(VocabularyTraining, IsDeterministicForASeedWhateverTheThreads) {
  std::mt19937_64 rng(15);
  const auto images = as_images(test::random_rows(4000, rng), 20);
  VocabularyOptions o = small(8, 3, 42);
  const auto a = Vocabulary::train(images, o).serialize();
  const auto b = Vocabulary::train(images, o).serialize();
  o.parallel = false;
  const auto c = Vocabulary::train(images, o).serialize();
  EXPECT_EQ(a, b);
  EXPECT_EQ(a, c);
  o.seed = 43;
  EXPECT_NE(Vocabulary::train(images, o).serialize(), a);
}

// idf = ln(N / n_i): words of clusters seen in 1, 2 and all 4 images.
TEST(VocabularyTraining, WeightsAreInverseDocumentFrequencies) {
  std::mt19937_64 rng(16);
  const auto set = test::clustered(test::random_rows(3, rng), 12, 4, rng);
  auto rows_of = [&](int cluster, int from, int to) {
    std::vector<cv::Mat> rows;
    for (int m = from; m < to; ++m) rows.push_back(set.descriptors.row(cluster * 12 + m));
    return rows;
  };
  auto image = [](std::vector<std::vector<cv::Mat>> parts) {
    std::vector<cv::Mat> rows;
    for (auto& p : parts) rows.insert(rows.end(), p.begin(), p.end());
    cv::Mat m;
    cv::vconcat(rows, m);
    return m;
  };
  // Cluster 0 in every image, cluster 1 in two, cluster 2 in one.
  const std::vector<cv::Mat> images = {image({rows_of(0, 0, 3), rows_of(1, 0, 6)}),
                                       image({rows_of(0, 3, 6), rows_of(1, 6, 12)}), image({rows_of(0, 6, 9)}),
                                       image({rows_of(0, 9, 12), rows_of(2, 0, 12)})};
  const Vocabulary v = Vocabulary::train(images, small(3, 1));
  ASSERT_EQ(v.n_words(), 3u);
  auto weight_of_cluster = [&](int c) { return v.lookup(set.descriptors.ptr<uint8_t>(c * 12)).weight; };
  EXPECT_DOUBLE_EQ(weight_of_cluster(0), 0.0);
  EXPECT_DOUBLE_EQ(weight_of_cluster(1), std::log(2.0));
  EXPECT_DOUBLE_EQ(weight_of_cluster(2), std::log(4.0));

  // TF-IDF vector of image 1 (3 x cluster 0, 6 x cluster 1): cluster 0 is a stop word.
  feature::FeatureGroups groups;
  BowVector bow;
  v.transform(images[1], 0, bow, groups);
  ASSERT_EQ(bow.size(), 1u);
  EXPECT_DOUBLE_EQ(bow.entries()[0].weight, 1.0);
  ASSERT_EQ(groups.size(), 1u);  // only the features that enter the bag of words
  EXPECT_EQ(groups.begin()->second, (std::vector<int>{3, 4, 5, 6, 7, 8}));

  // Term frequency alone counts every feature.
  VocabularyOptions tf = small(3, 1);
  tf.weighting = Weighting::Tf;
  const Vocabulary vt = Vocabulary::train(images, tf);
  const BowVector t = vt.transform(images[0]);
  ASSERT_EQ(t.size(), 2u);
  EXPECT_DOUBLE_EQ(t.weight(vt.lookup(set.descriptors.ptr<uint8_t>(0)).word), 1.0 / 3.0);
  EXPECT_DOUBLE_EQ(t.weight(vt.lookup(set.descriptors.ptr<uint8_t>(12)).word), 2.0 / 3.0);
  // Binary: every present word once.
  VocabularyOptions bin = small(3, 1);
  bin.weighting = Weighting::Binary;
  const BowVector b = Vocabulary::train(images, bin).transform(images[0]);
  ASSERT_EQ(b.size(), 2u);
  EXPECT_DOUBLE_EQ(b.entries()[0].weight, 0.5);
}

// Feature vectors group indices under the ancestor `levels_up` levels above the word.
TEST(VocabularyTransform, FeatureVectorsGroupByAncestor) {
  std::mt19937_64 rng(17);
  const cv::Mat d = test::random_rows(2000, rng);
  // 100 small images: hardly a word is in every one of them, so none is a stop word.
  const Vocabulary v = Vocabulary::train(as_images(d, 100), small(5, 3));
  const cv::Mat query = test::random_rows(300, rng);
  for (int levels_up = 0; levels_up <= 4; ++levels_up) {
    BowVector bow;
    feature::FeatureGroups groups;
    v.transform(query, levels_up, bow, groups);
    EXPECT_NEAR(l1_score(bow, v.transform(query)), 1.0, 1e-12);
    size_t total = 0;
    for (const auto& [node, indices] : groups) {
      EXPECT_TRUE(std::is_sorted(indices.begin(), indices.end()));
      for (int i : indices) {
        const WordLookup w = v.lookup(query.ptr<uint8_t>(i));
        EXPECT_GT(w.weight, 0.0);
        // The group node is the word's ancestor at the expected depth.
        NodeId n = v.word_node(w.word);
        for (int up = 0; up < levels_up && n != 0; ++up) n = v.parent(n);
        EXPECT_EQ(node, n);
      }
      total += indices.size();
    }
    EXPECT_EQ(total, 300u);
    if (levels_up >= 3) {
      EXPECT_EQ(groups.size(), 1u);
      EXPECT_EQ(groups.begin()->first, 0u);
    }
  }
}

TEST(VocabularyTraining, RejectsBadOptionsAndInput) {
  std::mt19937_64 rng(18);
  const std::vector<cv::Mat> images = {test::random_rows(50, rng)};
  EXPECT_THROW(Vocabulary::train(images, small(1, 3)), Error);
  EXPECT_THROW(Vocabulary::train(images, small(10, 0)), Error);
  EXPECT_THROW(Vocabulary::train(images, small(65, 2)), Error);
  EXPECT_THROW(Vocabulary::train({cv::Mat()}, small(10, 2)), Error);
  EXPECT_THROW(Vocabulary::train({cv::Mat(5, 16, CV_8U)}, small(10, 2)), Error);
  EXPECT_THROW(Vocabulary::train({cv::Mat(5, 32, CV_32F)}, small(10, 2)), Error);
  const Vocabulary v = Vocabulary::train(images, small(4, 2));
  EXPECT_THROW(v.transform(cv::Mat(3, 16, CV_8U)), Error);
  EXPECT_TRUE(v.transform(cv::Mat()).empty());
  EXPECT_EQ(parse_weighting("tf-idf"), Weighting::TfIdf);
  EXPECT_THROW(parse_weighting("bm25"), Error);
}
