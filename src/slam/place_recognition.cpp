#include "slam/place_recognition.h"

#include <algorithm>
#include <cstdlib>
#include <map>
#include <set>

#include "common/data_files.h"

namespace darkslam::slam {

std::filesystem::path default_vocabulary_path() {
  if (const char* env = std::getenv("DARKSLAM_VOCAB"); env && *env) return std::filesystem::path(env);
#ifdef DARKSLAM_INSTALL_VOCAB_DIR
  const std::filesystem::path install_dir(DARKSLAM_INSTALL_VOCAB_DIR);
#else
  const std::filesystem::path install_dir;
#endif
  return find_shipped_file("vocab", "darkslam_k10_L5.dsv", install_dir);
}

BowData compute_bow(const place::Vocabulary& vocabulary, const cv::Mat& descriptors) {
  BowData b;
  vocabulary.transform(descriptors, std::max(0, vocabulary.depth() - 2), b.bow, b.groups);
  return b;
}

std::vector<map::KeyFramePtr> relocalization_candidates(const map::MapGuard& lock, const map::Map& map, const place::BowVector& bow) {
  place::QueryOptions q;
  q.min_common_words_ratio = 0.8;
  return grouped_candidates(lock, map, bow, q);
}

std::vector<map::KeyFramePtr> grouped_candidates(const map::MapGuard& lock, const map::Map& map, const place::BowVector& bow,
                                                 const place::QueryOptions& q) {
  map::expect_held(lock, map);
  std::vector<map::KeyFramePtr> out;
  const place::KeyframeDatabase* db = map.database();
  if (!db || bow.empty()) return out;
  const auto candidates = db->query(bow, 0, q);
  std::map<uint64_t, double> score;
  for (const auto& c : candidates) score[c.id] = c.score;
  struct Group {
    double accumulated;
    map::KeyFramePtr best;
  };
  std::vector<Group> groups;
  for (const auto& c : candidates) {
    map::KeyFramePtr kf = map.keyframe(c.id);
    if (!kf || kf->bad()) continue;
    Group g{c.score, kf};
    double best = c.score;
    for (map::KeyFrame* n : kf->best_covisibles(10)) {
      const auto it = score.find(n->id());
      if (it == score.end()) continue;
      g.accumulated += it->second;
      if (it->second > best) {
        if (auto ptr = map.keyframe(n->id())) best = it->second, g.best = ptr;
      }
    }
    groups.push_back(g);
  }
  if (groups.empty()) return out;
  double max_acc = 0;
  for (const auto& g : groups) max_acc = std::max(max_acc, g.accumulated);
  std::sort(groups.begin(), groups.end(), [](const Group& a, const Group& b) { return a.accumulated > b.accumulated; });
  std::set<const map::KeyFrame*> seen;
  for (const auto& g : groups) {
    if (g.accumulated < 0.75 * max_acc) break;
    if (seen.insert(g.best.get()).second) out.push_back(g.best);
  }
  return out;
}

}  // namespace darkslam::slam
