// The vocabulary file: exact round trip, and clear errors for anything that is not one.
#include <gtest/gtest.h>

#include <fstream>
#include <random>

#include "common/error.h"
#include "place/vocabulary.h"
#include "place_test_data.h"
#include "support/test_support.h"

namespace fs = std::filesystem;
using namespace darkslam;
using namespace darkslam::place;

namespace {

Vocabulary small_vocabulary() {
  std::mt19937_64 rng(21);
  std::vector<cv::Mat> images;
  for (int i = 0; i < 12; ++i) images.push_back(test::random_rows(200, rng));
  VocabularyOptions o;
  o.k = 6;
  o.depth = 3;
  o.seed = 5;
  o.description = "twelve random images";
  return Vocabulary::train(images, o);
}

std::vector<uint8_t> read_bytes(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void write_bytes(const fs::path& p, const std::vector<uint8_t>& b) {
  std::ofstream out(p, std::ios::binary);
  out.write(reinterpret_cast<const char*>(b.data()), static_cast<std::streamsize>(b.size()));
}

// The message of the Error that loading `file` throws (empty when it loads).
std::string load_error(const fs::path& file) {
  try {
    Vocabulary::load(file);
  } catch (const Error& e) {
    return e.what();
  }
  return {};
}

}  // namespace

TEST(VocabularyFile, SaveLoadRoundTripIsExact) {
  test::TempDir dir;
  const Vocabulary v = small_vocabulary();
  v.save(dir / "v.dsv");
  const Vocabulary w = Vocabulary::load(dir / "v.dsv");
  EXPECT_EQ(w.serialize(), v.serialize());
  EXPECT_EQ(read_bytes(dir / "v.dsv"), v.serialize());
  EXPECT_EQ(w.checksum(), v.checksum());
  EXPECT_EQ(w.k(), 6);
  EXPECT_EQ(w.depth(), 3);
  EXPECT_EQ(w.n_nodes(), v.n_nodes());
  EXPECT_EQ(w.n_words(), v.n_words());
  EXPECT_EQ(w.weighting(), Weighting::TfIdf);
  EXPECT_EQ(w.scoring(), Scoring::L1);
  EXPECT_EQ(w.training().description, "twelve random images");
  EXPECT_EQ(w.training().images, 12u);
  EXPECT_EQ(w.training().descriptors, 2400u);
  EXPECT_EQ(w.training().seed, 5u);
  EXPECT_EQ(w.summary(), v.summary());
  for (WordId i = 0; i < v.n_words(); ++i) ASSERT_EQ(w.word_weight(i), v.word_weight(i));
  std::mt19937_64 rng(22);
  const cv::Mat q = test::random_rows(500, rng);
  EXPECT_EQ(w.transform(q), v.transform(q));
  EXPECT_TRUE(fs::exists(dir / "v.dsv"));
  // Written atomically: no temporary file left beside it.
  EXPECT_EQ(std::distance(fs::directory_iterator(dir.path()), fs::directory_iterator()), 1);
}

TEST(VocabularyFile, RejectsCorruptTruncatedAndForeignFiles) {
  test::TempDir dir;
  const std::vector<uint8_t> good = small_vocabulary().serialize();

  std::vector<uint8_t> flipped = good;
  flipped[good.size() / 2] ^= 0x10;
  write_bytes(dir / "corrupt.dsv", flipped);
  std::string e = load_error(dir / "corrupt.dsv");
  EXPECT_NE(e.find("corrupt.dsv"), std::string::npos) << e;
  EXPECT_NE(e.find("checksum mismatch"), std::string::npos) << e;

  for (size_t keep : {good.size() - 1, good.size() / 2, size_t{100}, size_t{20}, size_t{9}}) {
    write_bytes(dir / "short.dsv", std::vector<uint8_t>(good.begin(), good.begin() + static_cast<long>(keep)));
    e = load_error(dir / "short.dsv");
    EXPECT_NE(e.find("short.dsv"), std::string::npos) << e;
    EXPECT_NE(e.find("truncated"), std::string::npos) << "kept " << keep << ": " << e;
  }

  std::vector<uint8_t> longer = good;
  longer.push_back(0);
  write_bytes(dir / "long.dsv", longer);
  EXPECT_NE(load_error(dir / "long.dsv").find("checksum mismatch"), std::string::npos);

  std::vector<uint8_t> newer = good;
  newer[8] = 2;
  write_bytes(dir / "newer.dsv", newer);
  EXPECT_NE(load_error(dir / "newer.dsv").find("format version 2"), std::string::npos) << load_error(dir / "newer.dsv");

  test::write_file(dir / "ORBvoc.txt", "10 6  0 0\n0 0 252 188 188 242 169 109 85 143 187 171 148 0.0\n");
  e = load_error(dir / "ORBvoc.txt");
  EXPECT_NE(e.find("DBoW2 text vocabulary"), std::string::npos) << e;

  const std::vector<uint8_t> png = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n', 0, 0, 0, 13, 'I', 'H', 'D', 'R'};
  write_bytes(dir / "image.png", png);
  e = load_error(dir / "image.png");
  EXPECT_NE(e.find("not a DarkSLAM vocabulary"), std::string::npos) << e;
  EXPECT_NE(e.find("image.png"), std::string::npos) << e;

  write_bytes(dir / "empty.dsv", {});
  EXPECT_NE(load_error(dir / "empty.dsv").find("not a DarkSLAM vocabulary"), std::string::npos);
  EXPECT_NE(load_error(dir / "missing.dsv").find("not found"), std::string::npos);
  EXPECT_NE(load_error(dir.path()).find("directory"), std::string::npos);
}

// The vocabulary shipped in data/vocab loads and is what README says it is.
TEST(VocabularyFile, ShippedVocabularyLoads) {
  const Vocabulary v = Vocabulary::load(test::shipped_vocabulary());
  EXPECT_EQ(v.k(), 10);
  EXPECT_EQ(v.depth(), 5);
  EXPECT_EQ(v.weighting(), Weighting::TfIdf);
  EXPECT_GT(v.n_words(), 50000u);
  // Trained on ../shared/images/train (issue 19: never on a sequence it is evaluated on).
  const std::string& d = v.training().description;
  EXPECT_NE(d.find("pd_cc0_day"), std::string::npos) << d;
  EXPECT_NE(d.find("tum_fr3_office"), std::string::npos) << d;
  EXPECT_EQ(d.find("tum_fr1_rpy"), std::string::npos) << d;
  EXPECT_EQ(d.find("sice"), std::string::npos) << d << " (SICE is CC BY-NC)";
}
