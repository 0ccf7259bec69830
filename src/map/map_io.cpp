// The map file (see map_io.h for the layout).
#include "map/map_io.h"

#include <cassert>
#include <fmt/format.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <unordered_map>

#include "common/error.h"
#include "io/atomic_file.h"
#include "io/binary.h"

namespace fs = std::filesystem;

namespace darkslam::map {

namespace {

constexpr char kMagic[8] = {'D', 'S', 'L', 'A', 'M', 'M', 'A', 'P'};
constexpr char kVocabularyMagic[8] = {'D', 'S', 'L', 'A', 'M', 'V', 'O', 'C'};
constexpr size_t kHeader = 8 + 4 + 8;  // magic, version, payload size
constexpr size_t kTrailer = 4;         // crc32
constexpr uint64_t kNone = std::numeric_limits<uint64_t>::max();

using Writer = io::ByteWriter;

// Reads fields, failing with "<what>: corrupt: ..." past the end of its range (the checksum
// has passed by then, so that means a file written wrongly, not a damaged one).
class Reader {
 public:
  Reader(const uint8_t* data, size_t begin, size_t end, const std::string& what)
      : data_(data), pos_(begin), end_(end), what_(what) {}
  template <typename T>
  T get() {
    need(sizeof(T));
    uint64_t v = 0;
    for (size_t i = 0; i < sizeof(T); ++i) v |= uint64_t{data_[pos_ + i]} << (8 * i);
    pos_ += sizeof(T);
    if constexpr (sizeof(T) == 4) {
      return std::bit_cast<T>(static_cast<uint32_t>(v));
    } else {
      return std::bit_cast<T>(v);
    }
  }
  uint32_t u32() { return get<uint32_t>(); }
  uint64_t u64() { return get<uint64_t>(); }
  int32_t i32() { return get<int32_t>(); }
  int64_t i64() { return get<int64_t>(); }
  float f32() { return get<float>(); }
  double f64() { return get<double>(); }
  const uint8_t* bytes(size_t n) {
    need(n);
    const uint8_t* p = data_ + pos_;
    pos_ += n;
    return p;
  }
  // A count of items of at least `item_bytes` each that must fit in what is left.
  size_t count(uint64_t n, size_t item_bytes, const char* of) {
    if (item_bytes > 0 && n > (end_ - pos_) / item_bytes) {
      fail("{}: corrupt: {} {} do not fit in the {} bytes left", what_, n, of, end_ - pos_);
    }
    return static_cast<size_t>(n);
  }
  size_t left() const { return end_ - pos_; }

 private:
  void need(size_t n) {
    if (n > end_ - pos_) fail("{}: corrupt: the payload ends {} bytes early", what_, n - (end_ - pos_));
  }
  const uint8_t* data_;
  size_t pos_, end_;
  const std::string& what_;
};

bool same_value(double a, double b) { return std::abs(a - b) <= 1e-9 * std::max(1.0, std::abs(a)); }

std::string camera_text(const io::CameraParams& c) {
  std::string s = fmt::format("{}x{}, fx {} fy {} cx {} cy {}", c.width, c.height, c.fx, c.fy, c.cx, c.cy);
  if (c.k1 != 0 || c.k2 != 0 || c.p1 != 0 || c.p2 != 0 || c.k3 != 0) {
    s += fmt::format(", distortion k1 {} k2 {} p1 {} p2 {} k3 {}", c.k1, c.k2, c.p1, c.p2, c.k3);
  }
  return s;
}

bool same_camera(const io::CameraParams& a, const io::CameraParams& b) {
  return a.width == b.width && a.height == b.height && same_value(a.fx, b.fx) && same_value(a.fy, b.fy) &&
         same_value(a.cx, b.cx) && same_value(a.cy, b.cy) && same_value(a.k1, b.k1) && same_value(a.k2, b.k2) &&
         same_value(a.p1, b.p1) && same_value(a.p2, b.p2) && same_value(a.k3, b.k3);
}

void write_pose(Writer& w, const SE3& T) {
  const Quat& q = T.quat();
  w.f64(q.w());
  w.f64(q.x());
  w.f64(q.y());
  w.f64(q.z());
  for (int i = 0; i < 3; ++i) w.f64(T.translation()[i]);
}

SE3 read_pose(Reader& r, const std::string& what, uint64_t kf_id) {
  const double qw = r.f64(), qx = r.f64(), qy = r.f64(), qz = r.f64();
  Vec3 t;
  for (int i = 0; i < 3; ++i) t[i] = r.f64();
  const double norm = std::sqrt(qw * qw + qx * qx + qy * qy + qz * qz);
  if (!std::isfinite(norm) || std::abs(norm - 1.0) > 1e-6 || !t.allFinite()) {
    fail("{}: corrupt: keyframe {} has an invalid pose (|q| = {})", what, kf_id, norm);
  }
  // Stored as it was (unit to rounding), so the loaded pose is bit-identical.
  return SE3(Quat(qw, qx, qy, qz), t);
}

void write_vec3(Writer& w, const Vec3& v) {
  for (int i = 0; i < 3; ++i) w.f64(v[i]);
}
Vec3 read_vec3(Reader& r) {
  Vec3 v;
  for (int i = 0; i < 3; ++i) v[i] = r.f64();
  return v;
}

template <typename T>
std::vector<const T*> sorted_by_id(const std::vector<const T*>& items) {
  auto out = items;
  std::sort(out.begin(), out.end(), [](const T* a, const T* b) { return a->id() < b->id(); });
  return out;
}

}  // namespace

std::vector<uint8_t> serialize_map(const MapGuard& lock, const Map& map, const geometry::PinholeCamera& camera,
                                   const place::Vocabulary* vocabulary) {
  expect_held(lock, map);
  std::vector<uint8_t> out;
  size_t estimate = 4096;
  for (const auto& [id, kf] : map.keyframes()) estimate += 256 + kf->size() * 100;
  estimate += map.n_points() * 200;
  out.reserve(estimate);
  Writer w(out);
  w.bytes(kMagic, sizeof kMagic);
  w.u32(kMapFormatVersion);
  const size_t size_at = w.size();
  w.u64(0);  // payload size, patched below

  // Identity.
  w.u32(vocabulary ? vocabulary->checksum() : 0);
  w.u64(vocabulary ? vocabulary->n_words() : 0);
  const io::CameraParams& c = camera.params();
  for (double v : {camera.fx(), camera.fy(), camera.cx(), camera.cy(), c.k1, c.k2, c.p1, c.p2, c.k3}) w.f64(v);
  w.u32(static_cast<uint32_t>(camera.width()));
  w.u32(static_cast<uint32_t>(camera.height()));
  w.i32(map.id());
  w.u64(map.peek_next_keyframe_id());
  w.u64(map.peek_next_point_id());

  // Keyframes (in id order: Map::keyframes() is ordered).
  w.u64(map.n_keyframes());
  for (const auto& [id, kf_ptr] : map.keyframes()) {
    const KeyFrame& kf = *kf_ptr;
    const feature::FrameFeatures& f = kf.features();
    w.u64(kf.id());
    w.u64(kf.frame_index());
    w.i64(kf.t_ns());
    write_pose(w, kf.T_c_w());
    const KeyFrame* parent = kf.parent();
    w.u64(parent && map.keyframe(parent->id()).get() == parent ? parent->id() : kNone);
    w.u32(static_cast<uint32_t>(f.levels.n_levels));
    w.f64(f.levels.scale_factor);
    for (double v : {f.bounds.min_x, f.bounds.max_x, f.bounds.min_y, f.bounds.max_y}) w.f64(v);
    w.u32(static_cast<uint32_t>(f.size()));
    for (const cv::KeyPoint& kp : f.keypoints) {
      for (float v : {kp.pt.x, kp.pt.y, kp.size, kp.angle, kp.response}) w.f32(v);
      w.i32(kp.octave);
      w.i32(kp.class_id);
    }
    for (const Vec2& px : f.undistorted_px) w.f64(px.x()), w.f64(px.y());
    for (int i = 0; i < f.descriptors.rows; ++i) w.bytes(f.descriptors.ptr<uint8_t>(i), 32);
    // Keypoint -> point links to points of the map.
    std::vector<std::pair<uint32_t, uint64_t>> links;
    for (size_t i = 0; i < kf.size(); ++i) {
      const MapPointPtr& p = kf.point(i);
      if (!p || p->bad()) continue;
      const auto it = map.points().find(p->id());
      if (it == map.points().end() || it->second != p) continue;
      links.emplace_back(static_cast<uint32_t>(i), p->id());
    }
    w.u32(static_cast<uint32_t>(links.size()));
    for (const auto& [i, pid] : links) w.u32(i), w.u64(pid);
    // Covisibility links to keyframes of the map, by id.
    std::vector<std::pair<uint64_t, int>> conns;
    for (const auto& [other, weight] : kf.connections()) {
      if (map.keyframe(other->id()).get() == other) conns.emplace_back(other->id(), weight);
    }
    std::sort(conns.begin(), conns.end());
    w.u32(static_cast<uint32_t>(conns.size()));
    for (const auto& [oid, weight] : conns) w.u64(oid), w.i32(weight);
  }

  // Points, by id.
  std::vector<const MapPoint*> points;
  points.reserve(map.n_points());
  for (const auto& [id, p] : map.points()) points.push_back(p.get());
  points = sorted_by_id(points);
  w.u64(points.size());
  for (const MapPoint* p : points) {
    w.u64(p->id());
    w.u64(p->first_keyframe_id());
    write_vec3(w, p->position());
    const MapPoint::Derived d = p->derived();
    w.bytes(d.descriptor.data(), d.descriptor.size());
    write_vec3(w, d.normal);
    w.f64(d.min_distance);
    w.f64(d.max_distance);
    w.i32(d.n_visible);
    w.i32(d.n_found);
    std::vector<std::pair<uint64_t, uint32_t>> obs;
    for (const auto& [kf, idx] : p->observations()) {
      if (map.keyframe(kf->id()).get() == kf) obs.emplace_back(kf->id(), static_cast<uint32_t>(idx));
    }
    std::sort(obs.begin(), obs.end());
    const KeyFrame* ref = p->reference_keyframe();
    const bool ref_kept = ref && std::any_of(obs.begin(), obs.end(), [&](const auto& o) { return o.first == ref->id(); });
    w.u64(ref_kept ? ref->id() : kNone);
    w.u32(static_cast<uint32_t>(obs.size()));
    for (const auto& [kid, idx] : obs) w.u64(kid), w.u32(idx);
  }

  w.patch_u64(size_at, out.size() - kHeader);
  w.u32(io::crc32_of(out.data() + 8, out.size() - 8));
  return out;
}

size_t save_map(const fs::path& file, const Map& map, const geometry::PinholeCamera& camera,
                const place::Vocabulary* vocabulary) {
  std::vector<uint8_t> bytes;
  {
    const MapLock lock(map);
    bytes = serialize_map(lock, map, camera, vocabulary);
  }
  try {
    io::AtomicFile out(file);
    out.stream().write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
    out.commit();
  } catch (const Error& e) {
    fail("cannot save map {}: {}", file.string(), e.what());
  }
  return bytes.size();
}

std::shared_ptr<Map> deserialize_map(std::span<const uint8_t> bytes, const std::string& name,
                                     const geometry::PinholeCamera& camera, const MapLoadOptions& options,
                                     MapFileInfo* info) {
  const std::string what = fmt::format("map {}", name);
  if (bytes.size() < sizeof kMagic || std::memcmp(bytes.data(), kMagic, sizeof kMagic) != 0) {
    if (bytes.size() >= sizeof kVocabularyMagic &&
        std::memcmp(bytes.data(), kVocabularyMagic, sizeof kVocabularyMagic) == 0) {
      fail("{}: not a DarkSLAM map: it is a vocabulary file (DSLAMVOC)", what);
    }
    fail("{}: not a DarkSLAM map (no DSLAMMAP magic number at the start; {} bytes)", what, bytes.size());
  }
  if (bytes.size() < kHeader + kTrailer) {
    fail("{}: truncated: {} bytes, shorter than the {}-byte header and trailer", what, bytes.size(), kHeader + kTrailer);
  }
  Reader head(bytes.data(), sizeof kMagic, kHeader, what);
  const uint32_t version = head.u32();
  if (version > kMapFormatVersion) {
    fail("{}: format version {} is newer than this build of darkslam reads (version {}); load it with a newer "
         "darkslam",
         what, version, kMapFormatVersion);
  }
  if (version == 0) fail("{}: corrupt: format version 0", what);
  const uint64_t payload = head.u64();
  const uint64_t expected = uint64_t{kHeader} + kTrailer + std::min<uint64_t>(payload, uint64_t{1} << 62);
  if (bytes.size() < expected) {
    fail("{}: truncated: {} bytes, the header describes {} (the file was cut short)", what, bytes.size(), expected);
  }
  if (bytes.size() > expected) {
    fail("{}: corrupt: {} bytes, the header describes {} (extra bytes at the end)", what, bytes.size(), expected);
  }
  const size_t end = kHeader + static_cast<size_t>(payload);
  const uint32_t stored = Reader(bytes.data(), end, end + kTrailer, what).u32();
  const uint32_t computed = io::crc32_of(bytes.data() + 8, end - 8);
  if (stored != computed) {
    fail("{}: corrupt: checksum mismatch (stored crc32 {:08x}, computed {:08x})", what, stored, computed);
  }

  Reader r(bytes.data(), kHeader, end, what);
  MapFileInfo fi;
  fi.version = version;
  fi.bytes = bytes.size();
  fi.vocabulary_checksum = r.u32();
  fi.vocabulary_words = r.u64();
  io::CameraParams& c = fi.camera;
  for (double* v : {&c.fx, &c.fy, &c.cx, &c.cy, &c.k1, &c.k2, &c.p1, &c.p2, &c.k3}) *v = r.f64();
  c.width = static_cast<int>(r.u32());
  c.height = static_cast<int>(r.u32());
  fi.map_id = r.i32();
  const uint64_t next_kf_id = r.u64();
  const uint64_t next_point_id = r.u64();

  // Identity: the camera and the vocabulary must be this run's.
  io::CameraParams run_cam = camera.params();
  run_cam.fx = camera.fx(), run_cam.fy = camera.fy(), run_cam.cx = camera.cx(), run_cam.cy = camera.cy();
  run_cam.width = camera.width(), run_cam.height = camera.height();
  if (options.check_identity && !same_camera(c, run_cam)) {
    fail("{}: built for another camera ({}); this run's camera is {}", what, camera_text(c), camera_text(run_cam));
  }
  const place::Vocabulary* v = options.vocabulary;
  const uint32_t run_crc = v ? v->checksum() : 0;
  const uint64_t run_words = v ? v->n_words() : 0;
  if (options.check_identity && (fi.vocabulary_words != run_words || fi.vocabulary_checksum != run_crc)) {
    if (fi.vocabulary_words == 0) {
      fail("{}: built without a vocabulary; this run uses one (crc32 {:08x}, {} words): run with "
           "DarkSLAM.vocabulary: none, or build the map again",
           what, run_crc, run_words);
    }
    if (!v) {
      fail("{}: built with the vocabulary of crc32 {:08x} ({} words); this run has none: set DarkSLAM.vocabulary "
           "(or DARKSLAM_VOCAB) to that vocabulary",
           what, fi.vocabulary_checksum, fi.vocabulary_words);
    }
    fail("{}: built with another vocabulary (crc32 {:08x}, {} words); this run's vocabulary is crc32 {:08x} ({} "
         "words)",
         what, fi.vocabulary_checksum, fi.vocabulary_words, run_crc, run_words);
  }

  auto map = std::make_shared<Map>(options.map_id, v ? v->n_words() : 0);
  std::unordered_map<uint64_t, KeyFramePtr> kfs;
  std::vector<KeyFramePtr> kf_order;
  struct PendingKf {
    uint64_t parent;
    std::vector<std::pair<uint32_t, uint64_t>> links;
    std::vector<std::pair<uint64_t, int>> conns;
  };
  std::vector<PendingKf> pending;

  // Keyframes.
  const size_t n_kfs = r.count(r.u64(), 8 * 3 + 7 * 8 + 8 + 4 + 8 + 4 * 8 + 4 + 8, "keyframes");
  kf_order.reserve(n_kfs);
  pending.reserve(n_kfs);
  for (size_t k = 0; k < n_kfs; ++k) {
    const uint64_t id = r.u64();
    const uint64_t frame_index = r.u64();
    const int64_t t_ns = r.i64();
    const SE3 T_c_w = read_pose(r, what, id);
    PendingKf pk;
    pk.parent = r.u64();
    const uint32_t n_levels = r.u32();
    const double scale_factor = r.f64();
    feature::ImageBounds bounds;
    for (double* b : {&bounds.min_x, &bounds.max_x, &bounds.min_y, &bounds.max_y}) *b = r.f64();
    const size_t n = r.count(r.u32(), 28 + 16 + 32, "keypoints");
    std::vector<cv::KeyPoint> kps(n);
    for (cv::KeyPoint& kp : kps) {
      kp.pt.x = r.f32();
      kp.pt.y = r.f32();
      kp.size = r.f32();
      kp.angle = r.f32();
      kp.response = r.f32();
      kp.octave = r.i32();
      kp.class_id = r.i32();
    }
    std::vector<Vec2> und(n);
    for (Vec2& px : und) px.x() = r.f64(), px.y() = r.f64();
    cv::Mat desc(static_cast<int>(n), 32, CV_8U);
    if (n > 0) std::memcpy(desc.data, r.bytes(n * 32), n * 32);
    std::shared_ptr<const feature::FrameFeatures> features;
    try {
      if (n_levels < 1 || n_levels > 64) fail("{} pyramid levels", n_levels);
      const feature::ScaleLevels levels(static_cast<int>(n_levels), scale_factor);
      features = std::make_shared<const feature::FrameFeatures>(
          feature::FrameFeatures::restore(std::move(kps), std::move(und), std::move(desc), levels, bounds));
    } catch (const Error& e) {
      fail("{}: corrupt: keyframe {}: {}", what, id, e.what());
    }
    const size_t n_links = r.count(r.u32(), 12, "keypoint links");
    pk.links.resize(n_links);
    for (auto& [i, pid] : pk.links) {
      i = r.u32();
      pid = r.u64();
      if (i >= n) fail("{}: corrupt: keyframe {} links keypoint {} of {}", what, id, i, n);
    }
    const size_t n_conns = r.count(r.u32(), 12, "covisibility links");
    pk.conns.resize(n_conns);
    for (auto& [oid, weight] : pk.conns) oid = r.u64(), weight = r.i32();
    if (id >= next_kf_id) fail("{}: corrupt: keyframe id {} is not below the next keyframe id {}", what, id, next_kf_id);
    auto kf = std::make_shared<KeyFrame>(id, static_cast<size_t>(frame_index), t_ns, std::move(features), T_c_w);
    if (!kfs.emplace(id, kf).second) fail("{}: corrupt: keyframe id {} appears twice", what, id);
    kf_order.push_back(kf);
    pending.push_back(std::move(pk));
  }

  // Points.
  const size_t n_points = r.count(r.u64(), 8 * 2 + 24 + 32 + 24 + 16 + 8 + 8 + 4, "map points");
  std::unordered_map<uint64_t, MapPointPtr> points;
  points.reserve(n_points);
  std::vector<MapPointPtr> point_order;
  point_order.reserve(n_points);
  for (size_t j = 0; j < n_points; ++j) {
    const uint64_t id = r.u64();
    const uint64_t first_kf = r.u64();
    const Vec3 p_w = read_vec3(r);
    MapPoint::Derived d;
    std::memcpy(d.descriptor.data(), r.bytes(d.descriptor.size()), d.descriptor.size());
    d.normal = read_vec3(r);
    d.min_distance = r.f64();
    d.max_distance = r.f64();
    d.n_visible = r.i32();
    d.n_found = r.i32();
    const uint64_t ref_id = r.u64();
    if (!p_w.allFinite()) fail("{}: corrupt: map point {} has a non-finite position", what, id);
    if (!d.normal.allFinite() || !std::isfinite(d.min_distance) || !std::isfinite(d.max_distance)) {
      fail("{}: corrupt: map point {} has a non-finite viewing direction or distance range", what, id);
    }
    if (id >= next_point_id) fail("{}: corrupt: point id {} is not below the next point id {}", what, id, next_point_id);
    auto p = std::make_shared<MapPoint>(id, p_w, first_kf);
    const size_t n_obs = r.count(r.u32(), 12, "observations");
    KeyFrame* ref = nullptr;
    for (size_t o = 0; o < n_obs; ++o) {
      const uint64_t kid = r.u64();
      const uint32_t idx = r.u32();
      const auto it = kfs.find(kid);
      if (it == kfs.end()) fail("{}: corrupt: map point {} is observed by keyframe {}, which is not in the map", what, id, kid);
      if (idx >= it->second->size()) {
        fail("{}: corrupt: map point {} is observed by keypoint {} of keyframe {}, which has {}", what, id, idx, kid,
             it->second->size());
      }
      p->add_observation(it->second.get(), idx);
      if (kid == ref_id) ref = it->second.get();
    }
    if (ref_id != kNone && !ref) fail("{}: corrupt: map point {} has reference keyframe {} among none of its observations", what, id, ref_id);
    p->restore(d, ref);
    if (!points.emplace(id, p).second) fail("{}: corrupt: map point id {} appears twice", what, id);
    point_order.push_back(p);
  }
  if (r.left() != 0) fail("{}: corrupt: {} bytes left after the last map point", what, r.left());

  // Links, graph and tree.
  for (size_t k = 0; k < kf_order.size(); ++k) {
    KeyFrame& kf = *kf_order[k];
    const PendingKf& pk = pending[k];
    for (const auto& [i, pid] : pk.links) {
      const auto it = points.find(pid);
      if (it == points.end()) fail("{}: corrupt: keyframe {} links map point {}, which is not in the map", what, kf.id(), pid);
      kf.set_point(i, it->second);
    }
    for (const auto& [oid, weight] : pk.conns) {
      const auto it = kfs.find(oid);
      if (it == kfs.end() || oid == kf.id()) {
        fail("{}: corrupt: keyframe {} is linked to keyframe {}, which is not in the map", what, kf.id(), oid);
      }
      kf.add_connection(it->second.get(), weight);
    }
    if (pk.parent != kNone) {
      const auto it = kfs.find(pk.parent);
      if (it == kfs.end() || pk.parent == kf.id()) {
        fail("{}: corrupt: keyframe {} has parent {}, which is not in the map", what, kf.id(), pk.parent);
      }
      kf.set_parent(it->second.get());
    } else {
      kf.make_root();
    }
  }
  map->set_next_ids(next_kf_id, next_point_id);
  {
    const MapLock lock(*map);
    for (const auto& kf : kf_order) {
      if (options.compute_bow) options.compute_bow(*kf);
      map->add_keyframe(kf);
    }
    for (const auto& p : point_order) map->add_point(p);
  }
  fi.keyframes = kf_order.size();
  fi.points = point_order.size();
  if (info) *info = fi;
  return map;
}

std::shared_ptr<Map> load_map(const fs::path& file, const geometry::PinholeCamera& camera,
                              const MapLoadOptions& options, MapFileInfo* info) {
  std::error_code ec;
  if (!fs::exists(file, ec)) fail("map file not found: {}", file.string());
  if (fs::is_directory(file, ec)) fail("map {}: is a directory, not a file", file.string());
  std::ifstream in(file, std::ios::binary | std::ios::ate);
  if (!in) fail("map {}: cannot open for reading", file.string());
  const auto size = static_cast<size_t>(std::max<std::streamoff>(in.tellg(), 0));
  in.seekg(0);
  std::vector<uint8_t> bytes(size);
  if (size > 0 && !in.read(reinterpret_cast<char*>(bytes.data()), static_cast<std::streamsize>(size))) {
    fail("map {}: read error", file.string());
  }
  return deserialize_map(bytes, file.string(), camera, options, info);
}

}  // namespace darkslam::map
