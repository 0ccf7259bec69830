// The vocabulary file (".dsv"), version 1. Every number is little-endian.
//
//   offset  size  field
//   0       8     magic "DSLAMVOC"
//   8       4     u32 format version (1)
//   12      4     u32 header size H in bytes (60 + description size)
//   16      H     header: u32 k, u32 L, u32 weighting, u32 scoring, u32 descriptor bits (256),
//                 u32 nodes, u32 words, u32 max iterations, u64 training images,
//                 u64 training descriptors, u64 seed, u32 description size D, D bytes UTF-8
//                 description (images, extractor, command)
//           4(n-1) u32 parent of nodes 1 .. n-1 (breadth-first; siblings consecutive)
//           32n   node centres, root first (zeros)
//           8w    f64 word weights, words in node order
//   end-4   4     u32 CRC-32 (zlib) of every byte from offset 8 to the trailer
//
// Leaves (nodes without children) are the words, numbered in node order, so nothing else is
// stored. At k = 10, L = 5 and ~100 000 words the file is about 5 MB and loads in milliseconds.
#include <fmt/format.h>

#include <bit>
#include <cmath>
#include <cstring>
#include <fstream>
#include <memory>

#include "common/error.h"
#include "io/atomic_file.h"
#include "io/binary.h"
#include "place/vocabulary.h"

namespace fs = std::filesystem;

namespace darkslam::place {

namespace {

constexpr char kMagic[8] = {'D', 'S', 'L', 'A', 'M', 'V', 'O', 'C'};
constexpr uint32_t kVersion = 1;
constexpr size_t kFixedHeader = 9 * 4 + 3 * 8;  // header bytes before the description
constexpr size_t kPreamble = 16;                // magic, version, header size

using Writer = io::ByteWriter;

// Reads fields from a buffer whose size has been checked by the caller.
class Reader {
 public:
  Reader(const uint8_t* data, size_t pos) : data_(data), pos_(pos) {}
  uint32_t u32() {
    uint32_t v = 0;
    for (int i = 0; i < 4; ++i) v |= uint32_t{data_[pos_ + static_cast<size_t>(i)]} << (8 * i);
    pos_ += 4;
    return v;
  }
  uint64_t u64() {
    uint64_t v = 0;
    for (int i = 0; i < 8; ++i) v |= uint64_t{data_[pos_ + static_cast<size_t>(i)]} << (8 * i);
    pos_ += 8;
    return v;
  }
  double f64() { return std::bit_cast<double>(u64()); }
  const uint8_t* bytes(size_t n) {
    const uint8_t* p = data_ + pos_;
    pos_ += n;
    return p;
  }
  size_t pos() const { return pos_; }

 private:
  const uint8_t* data_;
  size_t pos_;
};

struct Header {
  uint32_t k = 0, depth = 0, weighting = 0, scoring = 0, bits = 0, nodes = 0, words = 0, max_iterations = 0;
  uint64_t images = 0, descriptors = 0, seed = 0;
  std::string description;
};

// Size of the whole file the header describes.
uint64_t expected_size(const Header& h, uint32_t header_bytes) {
  return kPreamble + uint64_t{header_bytes} + 4ull * (h.nodes > 0 ? h.nodes - 1 : 0) + 32ull * h.nodes +
         8ull * h.words + 4;
}

bool looks_like_text_vocabulary(std::span<const uint8_t> bytes) {
  // ORB-SLAM2's ORBvoc.txt starts with "k L scoring weighting", e.g. "10 6  0 0".
  size_t digits = 0, i = 0;
  for (; i < bytes.size() && i < 16; ++i) {
    const char c = static_cast<char>(bytes[i]);
    if (c >= '0' && c <= '9') {
      ++digits;
    } else if (c != ' ' && c != '\t') {
      break;
    }
  }
  return digits >= 2 && i < bytes.size() && (bytes[i] == '\n' || bytes[i] == '\r');
}

}  // namespace

uint32_t Vocabulary::stored_checksum(std::span<const uint8_t> bytes) {
  Reader r(bytes.data(), bytes.size() - 4);
  return r.u32();
}

std::vector<uint8_t> Vocabulary::serialize() const {
  std::vector<uint8_t> out;
  out.reserve(kPreamble + kFixedHeader + training_.description.size() + n_nodes() * 36 + n_words() * 8 + 4);
  Writer w(out);
  w.bytes(kMagic, sizeof kMagic);
  w.u32(kVersion);
  w.u32(static_cast<uint32_t>(kFixedHeader + training_.description.size()));
  w.u32(static_cast<uint32_t>(k_));
  w.u32(static_cast<uint32_t>(depth_));
  w.u32(static_cast<uint32_t>(weighting_));
  w.u32(static_cast<uint32_t>(scoring_));
  w.u32(8 * kDescriptorBytes);
  w.u32(static_cast<uint32_t>(n_nodes()));
  w.u32(static_cast<uint32_t>(n_words()));
  w.u32(static_cast<uint32_t>(training_.max_iterations));
  w.u64(training_.images);
  w.u64(training_.descriptors);
  w.u64(training_.seed);
  w.u32(static_cast<uint32_t>(training_.description.size()));
  w.bytes(training_.description.data(), training_.description.size());
  for (size_t i = 1; i < n_nodes(); ++i) w.u32(parent_[i]);
  w.bytes(descriptors_.data(), descriptors_.size());
  for (double weight : word_weight_) w.f64(weight);
  w.u32(io::crc32_of(out.data() + 8, out.size() - 8));
  return out;
}

void Vocabulary::save(const fs::path& file) const {
  const std::vector<uint8_t> bytes = serialize();
  io::AtomicFile out(file);
  out.stream().write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  out.commit();
}

Vocabulary Vocabulary::load(const fs::path& file) {
  std::error_code ec;
  if (!fs::exists(file, ec)) fail("vocabulary file not found: {}", file.string());
  if (fs::is_directory(file, ec)) fail("vocabulary {}: is a directory, not a file", file.string());
  std::ifstream in(file, std::ios::binary | std::ios::ate);
  if (!in) fail("vocabulary {}: cannot open for reading", file.string());
  const auto size = static_cast<size_t>(std::max<std::streamoff>(in.tellg(), 0));
  in.seekg(0);
  // Not zero-filled first: the file overwrites it all (a few ms less for a 5 MB file).
  const std::unique_ptr<uint8_t[]> bytes(new uint8_t[std::max<size_t>(size, 1)]);
  if (!in.read(reinterpret_cast<char*>(bytes.get()), static_cast<std::streamsize>(size))) {
    fail("vocabulary {}: read error", file.string());
  }
  return deserialize(std::span<const uint8_t>(bytes.get(), size), file.string());
}

Vocabulary Vocabulary::deserialize(std::span<const uint8_t> bytes, const std::string& name) {
  const std::string what = fmt::format("vocabulary {}", name);
  if (bytes.size() < sizeof kMagic || std::memcmp(bytes.data(), kMagic, sizeof kMagic) != 0) {
    if (looks_like_text_vocabulary(bytes)) {
      fail("{}: not a DarkSLAM vocabulary; it looks like a DBoW2 text vocabulary (ORB-SLAM2's ORBvoc.txt), which "
           "darkslam does not read: train one with `darkslam vocab train`",
           what);
    }
    fail("{}: not a DarkSLAM vocabulary (no DSLAMVOC magic number at the start; {} bytes)", what, bytes.size());
  }
  if (bytes.size() < kPreamble) fail("{}: truncated: {} bytes, shorter than the file preamble", what, bytes.size());
  Reader r(bytes.data(), sizeof kMagic);
  const uint32_t version = r.u32();
  if (version != kVersion) {
    fail("{}: format version {}; this build of darkslam reads version {} (retrain or use a matching build)", what,
         version, kVersion);
  }
  const uint32_t header_bytes = r.u32();

  // Header first (when it is all there), so a short file can be told apart from a damaged one.
  Header h;
  bool header_complete = header_bytes >= kFixedHeader && kPreamble + uint64_t{header_bytes} <= bytes.size();
  if (header_complete) {
    h.k = r.u32();
    h.depth = r.u32();
    h.weighting = r.u32();
    h.scoring = r.u32();
    h.bits = r.u32();
    h.nodes = r.u32();
    h.words = r.u32();
    h.max_iterations = r.u32();
    h.images = r.u64();
    h.descriptors = r.u64();
    h.seed = r.u64();
    const uint32_t description_bytes = r.u32();
    if (kFixedHeader + uint64_t{description_bytes} != header_bytes) {
      header_complete = false;
    } else {
      const uint8_t* d = r.bytes(description_bytes);
      h.description.assign(reinterpret_cast<const char*>(d), description_bytes);
    }
  }
  const uint64_t expected = header_complete ? expected_size(h, header_bytes) : 0;
  if (header_complete && bytes.size() < expected) {
    fail("{}: truncated: {} bytes, the header describes {} ({} nodes, {} words)", what, bytes.size(), expected,
         h.nodes, h.words);
  }
  if (bytes.size() < kPreamble + kFixedHeader + 4) {
    fail("{}: truncated: {} bytes, shorter than the header", what, bytes.size());
  }
  const uint32_t stored = stored_checksum(bytes);
  const uint32_t computed = io::crc32_of(bytes.data() + 8, bytes.size() - 12);
  if (stored != computed) {
    fail("{}: corrupt: checksum mismatch (stored crc32 {:08x}, computed {:08x})", what, stored, computed);
  }
  if (!header_complete) fail("{}: corrupt: header size {} does not match its fields", what, header_bytes);
  if (bytes.size() != expected) {
    fail("{}: corrupt: {} bytes, the header describes {} ({} nodes, {} words)", what, bytes.size(), expected, h.nodes,
         h.words);
  }
  if (h.bits != 8 * kDescriptorBytes) {
    fail("{}: descriptors of {} bits; darkslam uses 256-bit ORB descriptors", what, h.bits);
  }
  if (h.weighting > static_cast<uint32_t>(Weighting::Binary)) fail("{}: unknown weighting code {}", what, h.weighting);
  if (h.scoring > static_cast<uint32_t>(Scoring::L1)) fail("{}: unknown scoring code {}", what, h.scoring);
  if (h.k < 2 || h.k > 64 || h.depth < 1 || h.depth > 10) {
    fail("{}: corrupt: k = {}, L = {} (expected k 2 .. 64, L 1 .. 10)", what, h.k, h.depth);
  }
  if (h.nodes == 0) fail("{}: corrupt: no nodes", what);

  Vocabulary v;
  v.k_ = static_cast<int>(h.k);
  v.depth_ = static_cast<int>(h.depth);
  v.weighting_ = static_cast<Weighting>(h.weighting);
  v.scoring_ = static_cast<Scoring>(h.scoring);
  v.training_ = {h.images, h.descriptors, h.seed, static_cast<int>(h.max_iterations), std::move(h.description)};
  v.checksum_ = stored;
  v.parent_.resize(h.nodes);
  v.parent_[0] = kNoNode;
  for (size_t i = 1; i < h.nodes; ++i) v.parent_[i] = r.u32();
  const uint8_t* centres = r.bytes(size_t{h.nodes} * kDescriptorBytes);
  v.descriptors_.assign(centres, centres + size_t{h.nodes} * kDescriptorBytes);
  v.derive_structure(what + ": corrupt");
  if (v.n_words() != h.words) fail("{}: corrupt: the tree has {} leaves, the header {} words", what, v.n_words(), h.words);
  v.word_weight_.resize(h.words);
  for (size_t w = 0; w < h.words; ++w) {
    const double weight = r.f64();
    if (!std::isfinite(weight) || weight < 0) fail("{}: corrupt: word {} has weight {}", what, w, weight);
    v.word_weight_[w] = weight;
  }
  return v;
}

}  // namespace darkslam::place
