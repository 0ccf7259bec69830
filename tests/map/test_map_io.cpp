// The map file: save -> load gives the same map, and bad files are clear errors.
#include <gtest/gtest.h>

#include <fstream>
#include <random>
#include <set>

#include "common/error.h"
#include "io/text.h"
#include "map/map_io.h"
#include "support/test_support.h"

namespace fs = std::filesystem;
using namespace darkslam;
using namespace darkslam::map;

namespace {

io::CameraParams camera_params() {
  io::CameraParams c;
  c.fx = 517.3, c.fy = 516.5, c.cx = 318.6, c.cy = 255.3;
  c.k1 = 0.2624, c.k2 = -0.9531, c.p1 = -0.0054, c.p2 = 0.0026, c.k3 = 1.1633;
  c.width = 640, c.height = 480;
  return c;
}

cv::Mat random_descriptors(int n, std::mt19937& rng) {
  cv::Mat d(n, 32, CV_8U);
  for (int i = 0; i < n; ++i)
    for (int b = 0; b < 32; ++b) d.at<uint8_t>(i, b) = static_cast<uint8_t>(rng());
  return d;
}

std::shared_ptr<const feature::FrameFeatures> random_features(int n, std::mt19937& rng,
                                                              const geometry::PinholeCamera& camera) {
  std::uniform_real_distribution<float> ux(5.f, 635.f), uy(5.f, 475.f), angle(0.f, 360.f), resp(0.f, 100.f);
  std::vector<cv::KeyPoint> kps;
  for (int i = 0; i < n; ++i) {
    const int octave = static_cast<int>(rng() % 8);
    kps.emplace_back(cv::Point2f(ux(rng), uy(rng)), 31.f * std::pow(1.2f, static_cast<float>(octave)), angle(rng),
                     resp(rng), octave, static_cast<int>(rng() % 5) - 1);
  }
  return std::make_shared<const feature::FrameFeatures>(
      feature::FrameFeatures::build(std::move(kps), random_descriptors(n, rng), feature::ScaleLevels(8, 1.2), camera));
}

place::Vocabulary small_vocabulary(uint64_t seed) {
  std::mt19937 rng(static_cast<uint32_t>(seed));
  std::vector<cv::Mat> images;
  for (int i = 0; i < 6; ++i) images.push_back(random_descriptors(200, rng));
  place::VocabularyOptions o;
  o.k = 4;
  o.depth = 3;
  o.seed = seed;
  o.parallel = false;
  return place::Vocabulary::train(images, o);
}

// A map with 6 keyframes (one of them culled afterwards), 300 points seen by 2-4 keyframes,
// the covisibility graph, the spanning tree, and points with their derived fields set.
std::shared_ptr<Map> make_map(const geometry::PinholeCamera& camera, uint32_t seed) {
  std::mt19937 rng(seed);
  auto m = std::make_shared<Map>(3);
  std::vector<KeyFramePtr> kfs;
  for (int k = 0; k < 6; ++k) {
    const SE3 T_c_w(Quat(Eigen::AngleAxisd(0.05 * k, Vec3(0.2, 1, 0.1).normalized())), Vec3(-0.1 * k, 0.02 * k, 0.01));
    kfs.push_back(std::make_shared<KeyFrame>(m->next_keyframe_id(), static_cast<size_t>(10 * k), 1'000'000'000 + 33'333'333 * k,
                                             random_features(400, rng, camera), T_c_w));
    m->add_keyframe(kfs.back());
  }
  std::vector<std::set<size_t>> used(kfs.size());
  for (int j = 0; j < 300; ++j) {
    auto p = std::make_shared<MapPoint>(m->next_point_id(), Vec3(0.01 * j - 1.5, 0.003 * j, 2.0 + 0.001 * j), 0);
    const size_t first = rng() % 4, n_obs = 2 + rng() % 3;
    for (size_t o = 0; o < n_obs && first + o < kfs.size(); ++o) {
      const size_t k = first + o;
      size_t idx;
      do idx = rng() % kfs[k]->features().size();
      while (!used[k].insert(idx).second);
      p->add_observation(kfs[k].get(), idx);
      kfs[k]->set_point(idx, p);
    }
    p->update_descriptor();
    p->update_normal_and_depth();
    p->increase_visible(static_cast<int>(rng() % 7));
    p->increase_found(static_cast<int>(rng() % 3));
    m->add_point(p);
  }
  for (auto& kf : kfs) kf->update_connections(15);  // ORB-SLAM's theta_min
  // A culled keyframe and a culled point: neither is saved.
  kfs[4]->set_bad();
  m->erase_keyframe(kfs[4].get());
  const MapPointPtr culled = m->points().begin()->second;
  culled->set_bad();
  m->erase_point(culled.get());
  for (int j = 0; j < 3; ++j) m->next_point_id();  // ids handed out to points that were culled
  return m;
}

std::map<uint64_t, int> connection_ids(const KeyFrame& kf) {
  std::map<uint64_t, int> out;
  for (const auto& [other, w] : kf.connections()) out[other->id()] = w;
  return out;
}

std::vector<uint64_t> ids(const std::vector<KeyFrame*>& kfs) {
  std::vector<uint64_t> out;
  for (const KeyFrame* k : kfs) out.push_back(k->id());
  return out;
}

void expect_same_map(const Map& a, const Map& b) {
  ASSERT_EQ(a.n_keyframes(), b.n_keyframes());
  ASSERT_EQ(a.n_points(), b.n_points());
  EXPECT_EQ(a.peek_next_keyframe_id(), b.peek_next_keyframe_id());
  EXPECT_EQ(a.peek_next_point_id(), b.peek_next_point_id());
  for (const auto& [id, ka] : a.keyframes()) {
    SCOPED_TRACE("keyframe " + std::to_string(id));
    const KeyFramePtr kb = b.keyframe(id);
    ASSERT_TRUE(kb);
    EXPECT_EQ(ka->frame_index(), kb->frame_index());
    EXPECT_EQ(ka->t_ns(), kb->t_ns());
    EXPECT_LT((ka->T_c_w().matrix() - kb->T_c_w().matrix()).cwiseAbs().maxCoeff(), 1e-14);
    EXPECT_EQ(ka->parent() ? int64_t(ka->parent()->id()) : -1, kb->parent() ? int64_t(kb->parent()->id()) : -1);
    const auto& fa = ka->features();
    const auto& fb = kb->features();
    ASSERT_EQ(fa.size(), fb.size());
    EXPECT_EQ(fa.levels.n_levels, fb.levels.n_levels);
    EXPECT_EQ(fa.levels.scale_factor, fb.levels.scale_factor);
    EXPECT_EQ(fa.levels.inv_sigma2, fb.levels.inv_sigma2);
    EXPECT_EQ(fa.bounds.min_x, fb.bounds.min_x);
    EXPECT_EQ(fa.bounds.max_y, fb.bounds.max_y);
    for (size_t i = 0; i < fa.size(); ++i) {
      const cv::KeyPoint &p = fa.keypoints[i], &q = fb.keypoints[i];
      ASSERT_TRUE(p.pt == q.pt && p.size == q.size && p.angle == q.angle && p.response == q.response &&
                  p.octave == q.octave && p.class_id == q.class_id)
          << "keypoint " << i;
      ASSERT_EQ(fa.undistorted_px[i], fb.undistorted_px[i]) << "undistorted point " << i;
      ASSERT_EQ(ka->point(i) ? int64_t(ka->point(i)->id()) : -1, kb->point(i) ? int64_t(kb->point(i)->id()) : -1)
          << "map point of keypoint " << i;
    }
    EXPECT_EQ(cv::norm(fa.descriptors, fb.descriptors, cv::NORM_HAMMING), 0.0);
    // The grid is rebuilt: area queries agree.
    for (double x : {40.0, 320.0, 600.0})
      EXPECT_EQ(fa.features_in_area(x, 240, 60), fb.features_in_area(x, 240, 60));
    EXPECT_EQ(connection_ids(*ka), connection_ids(*kb));
    EXPECT_EQ(ids(ka->best_covisibles(100)), ids(kb->best_covisibles(100)));
    std::set<uint64_t> ca, cb;
    for (const KeyFrame* c : ka->children()) ca.insert(c->id());
    for (const KeyFrame* c : kb->children()) cb.insert(c->id());
    EXPECT_EQ(ca, cb);
  }
  for (const auto& [id, pa] : a.points()) {
    SCOPED_TRACE("point " + std::to_string(id));
    const auto it = b.points().find(id);
    ASSERT_NE(it, b.points().end());
    const MapPoint& pb = *it->second;
    EXPECT_EQ(pa->first_keyframe_id(), pb.first_keyframe_id());
    EXPECT_EQ(pa->position(), pb.position());
    EXPECT_EQ(pa->descriptor(), pb.descriptor());
    EXPECT_EQ(pa->normal(), pb.normal());
    EXPECT_EQ(pa->min_distance(), pb.min_distance());
    EXPECT_EQ(pa->max_distance(), pb.max_distance());
    EXPECT_EQ(pa->found_ratio(), pb.found_ratio());
    EXPECT_EQ(pa->derived().n_visible, pb.derived().n_visible);
    ASSERT_TRUE(pa->reference_keyframe() && pb.reference_keyframe());
    EXPECT_EQ(pa->reference_keyframe()->id(), pb.reference_keyframe()->id());
    std::map<uint64_t, size_t> oa, ob;
    for (const auto& [kf, idx] : pa->observations()) oa[kf->id()] = idx;
    for (const auto& [kf, idx] : pb.observations()) ob[kf->id()] = idx;
    EXPECT_EQ(oa, ob);
    EXPECT_EQ(pa->predict_level(1.7, std::log(1.2), 8), pb.predict_level(1.7, std::log(1.2), 8));
  }
}

struct Fixture {
  geometry::PinholeCamera camera{camera_params()};
  place::Vocabulary vocabulary = small_vocabulary(7);
  std::shared_ptr<Map> map = make_map(camera, 11);
  std::vector<uint8_t> bytes() {
    const MapLock lock(*map);
    return serialize_map(lock, *map, camera, &vocabulary);
  }
  MapLoadOptions options() const {
    MapLoadOptions o;
    o.vocabulary = &vocabulary;
    return o;
  }
};

void write_bytes(const fs::path& file, const std::vector<uint8_t>& bytes) {
  std::ofstream out(file, std::ios::binary);
  out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
}

// The message of the Error that loading `file` throws ("" when it loads).
std::string load_error(const fs::path& file, const geometry::PinholeCamera& camera, const MapLoadOptions& o) {
  try {
    load_map(file, camera, o);
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(MapIo, RoundTripKeepsEveryField) {
  Fixture f;
  const std::vector<uint8_t> bytes = f.bytes();
  MapFileInfo info;
  MapLoadOptions o = f.options();
  o.map_id = 0;
  const auto loaded = deserialize_map(bytes, "test", f.camera, o, &info);
  EXPECT_EQ(loaded->id(), 0);
  EXPECT_EQ(info.map_id, 3);
  EXPECT_EQ(info.version, kMapFormatVersion);
  EXPECT_EQ(info.keyframes, 5u);
  EXPECT_EQ(info.points, 299u);
  EXPECT_EQ(info.bytes, bytes.size());
  EXPECT_EQ(info.vocabulary_checksum, f.vocabulary.checksum());
  EXPECT_EQ(info.vocabulary_words, f.vocabulary.n_words());
  EXPECT_EQ(info.camera.k3, camera_params().k3);
  EXPECT_EQ(loaded->keyframe(4), nullptr) << "the culled keyframe is not saved";
  expect_same_map(*f.map, *loaded);
  // Saving the loaded map (under the saved id) gives the same bytes.
  o.map_id = 3;
  const auto same_id = deserialize_map(bytes, "test", f.camera, o);
  std::vector<uint8_t> again;
  {
    const MapLock lock(*same_id);
    again = serialize_map(lock, *same_id, f.camera, &f.vocabulary);
  }
  EXPECT_TRUE(again == bytes);
}

TEST(MapIo, SavedFileLoadsAndRebuildsTheKeyframeDatabase) {
  Fixture f;
  test::TempDir dir;
  const fs::path file = dir / "sub" / "room.dsm";
  const size_t size = save_map(file, *f.map, f.camera, &f.vocabulary);
  EXPECT_EQ(fs::file_size(file), size);
  for (const auto& e : fs::directory_iterator(dir / "sub")) EXPECT_EQ(e.path().filename(), "room.dsm");
  MapLoadOptions o = f.options();
  int bow_calls = 0;
  o.compute_bow = [&](KeyFrame& kf) {
    ++bow_calls;
    place::BowVector bow;
    feature::FeatureGroups groups;
    f.vocabulary.transform(kf.features().descriptors, 1, bow, groups);
    kf.set_bow(std::move(bow), std::move(groups));
  };
  const auto loaded = load_map(file, f.camera, o);
  EXPECT_EQ(bow_calls, 5);
  ASSERT_NE(loaded->database(), nullptr);
  EXPECT_EQ(loaded->database()->size(), 5u);
  for (const auto& [id, kf] : loaded->keyframes()) {
    ASSERT_TRUE(kf->has_bow());
    const auto best = loaded->database()->query(kf->bow(), 1);
    ASSERT_EQ(best.size(), 1u);
    EXPECT_EQ(best[0].id, id) << "a keyframe's own bag of words finds it first";
  }
  expect_same_map(*f.map, *loaded);
}

TEST(MapIo, MapWithoutVocabularyRoundTrips) {
  Fixture f;
  test::TempDir dir;
  save_map(dir / "m.dsm", *f.map, f.camera, nullptr);
  const auto loaded = load_map(dir / "m.dsm", f.camera, {});
  EXPECT_EQ(loaded->database(), nullptr);
  expect_same_map(*f.map, *loaded);
}

TEST(MapIo, TruncatedFileIsAnErrorNamingTheFile) {
  Fixture f;
  test::TempDir dir;
  const std::vector<uint8_t> bytes = f.bytes();
  for (size_t keep : {size_t{0}, size_t{5}, size_t{15}, size_t{40}, bytes.size() / 2, bytes.size() - 1}) {
    SCOPED_TRACE(keep);
    const fs::path file = dir / "cut.dsm";
    write_bytes(file, std::vector<uint8_t>(bytes.begin(), bytes.begin() + static_cast<long>(keep)));
    const std::string e = load_error(file, f.camera, f.options());
    EXPECT_NE(e.find(file.string()), std::string::npos) << e;
    if (keep >= 8) {
      EXPECT_NE(e.find("truncated"), std::string::npos) << e;
    } else {
      EXPECT_NE(e.find("not a DarkSLAM map"), std::string::npos) << e;
    }
  }
}

TEST(MapIo, CorruptFileIsAChecksumError) {
  Fixture f;
  test::TempDir dir;
  const std::vector<uint8_t> bytes = f.bytes();
  std::mt19937 rng(5);
  for (int trial = 0; trial < 5; ++trial) {
    std::vector<uint8_t> bad = bytes;
    const size_t at = 20 + rng() % (bad.size() - 24);
    bad[at] ^= static_cast<uint8_t>(1u << (rng() % 8));
    write_bytes(dir / "bad.dsm", bad);
    const std::string e = load_error(dir / "bad.dsm", f.camera, f.options());
    EXPECT_NE(e.find((dir / "bad.dsm").string()), std::string::npos) << e;
    EXPECT_NE(e.find("corrupt: checksum mismatch"), std::string::npos) << "byte " << at << ": " << e;
  }
  // Extra bytes at the end.
  std::vector<uint8_t> longer = bytes;
  longer.push_back(0);
  write_bytes(dir / "long.dsm", longer);
  EXPECT_NE(load_error(dir / "long.dsm", f.camera, f.options()).find("extra bytes"), std::string::npos);
}

TEST(MapIo, ForeignFileIsAnError) {
  Fixture f;
  test::TempDir dir;
  test::write_file(dir / "notes.txt", "hello, this is not a map\n");
  std::string e = load_error(dir / "notes.txt", f.camera, f.options());
  EXPECT_NE(e.find("map " + (dir / "notes.txt").string() + ": not a DarkSLAM map"), std::string::npos) << e;
  f.vocabulary.save(dir / "voc.dsv");
  e = load_error(dir / "voc.dsv", f.camera, f.options());
  EXPECT_NE(e.find("it is a vocabulary file"), std::string::npos) << e;
  e = load_error(dir / "none.dsm", f.camera, f.options());
  EXPECT_NE(e.find("map file not found: " + (dir / "none.dsm").string()), std::string::npos) << e;
  e = load_error(dir.path(), f.camera, f.options());
  EXPECT_NE(e.find("is a directory"), std::string::npos) << e;
}

TEST(MapIo, NewerVersionIsAnError) {
  Fixture f;
  test::TempDir dir;
  std::vector<uint8_t> bytes = f.bytes();
  bytes[8] = static_cast<uint8_t>(kMapFormatVersion + 1);
  write_bytes(dir / "new.dsm", bytes);
  const std::string e = load_error(dir / "new.dsm", f.camera, f.options());
  EXPECT_NE(e.find((dir / "new.dsm").string()), std::string::npos) << e;
  EXPECT_NE(e.find(fmt::format("format version {} is newer", kMapFormatVersion + 1)), std::string::npos) << e;
}

TEST(MapIo, MapOfAnotherCameraIsRefused) {
  Fixture f;
  test::TempDir dir;
  save_map(dir / "m.dsm", *f.map, f.camera, &f.vocabulary);
  io::CameraParams other = camera_params();
  other.fx += 1.0;
  std::string e = load_error(dir / "m.dsm", geometry::PinholeCamera(other), f.options());
  EXPECT_NE(e.find("built for another camera"), std::string::npos) << e;
  EXPECT_NE(e.find("fx 518.3"), std::string::npos) << e;
  other = camera_params();
  other.width = 752;
  e = load_error(dir / "m.dsm", geometry::PinholeCamera(other), f.options());
  EXPECT_NE(e.find("another camera (640x480"), std::string::npos) << e;
  other = camera_params();
  other.k1 = 0;
  e = load_error(dir / "m.dsm", geometry::PinholeCamera(other), f.options());
  EXPECT_NE(e.find("another camera"), std::string::npos) << e;
  EXPECT_EQ(load_error(dir / "m.dsm", f.camera, f.options()), "");
}

TEST(MapIo, MapOfAnotherVocabularyIsRefused) {
  Fixture f;
  test::TempDir dir;
  save_map(dir / "m.dsm", *f.map, f.camera, &f.vocabulary);
  const place::Vocabulary other = small_vocabulary(8);
  ASSERT_NE(other.checksum(), f.vocabulary.checksum());
  MapLoadOptions o;
  o.vocabulary = &other;
  std::string e = load_error(dir / "m.dsm", f.camera, o);
  EXPECT_NE(e.find("built with another vocabulary"), std::string::npos) << e;
  EXPECT_NE(e.find(fmt::format("{:08x}", f.vocabulary.checksum())), std::string::npos) << e;
  e = load_error(dir / "m.dsm", f.camera, {});
  EXPECT_NE(e.find("this run has none"), std::string::npos) << e;
  save_map(dir / "plain.dsm", *f.map, f.camera, nullptr);
  e = load_error(dir / "plain.dsm", f.camera, f.options());
  EXPECT_NE(e.find("built without a vocabulary"), std::string::npos) << e;
}
