// Bag-of-words helpers of the SLAM core: the BoW of a frame or keyframe, and the keyframes a
// lost frame may be relocalized against (ORB-SLAM2's DetectRelocalizationCandidates).
#pragma once

#include <filesystem>
#include <memory>
#include <vector>

#include <opencv2/core/mat.hpp>

#include "feature/matcher.h"
#include "map/map.h"
#include "place/bow.h"
#include "place/vocabulary.h"

namespace darkslam::slam {

struct BowData {
  place::BowVector bow;
  feature::FeatureGroups groups;  // vocabulary node two levels below the root -> feature indices
};

// The vocabulary to use when none is named: $DARKSLAM_VOCAB, else the one shipped in the
// repository (data/vocab/darkslam_k10_L5.dsv, looked up from the binary this code is linked
// into: a build tree's data/vocab, an install tree's share/darkslam/vocab, the install prefix
// configured; then under the working directory). Empty when none is found.
std::filesystem::path default_vocabulary_path();

BowData compute_bow(const place::Vocabulary& vocabulary, const cv::Mat& descriptors);

// Keyframes of `map` similar to `bow` that pass `query` (e.g. sharing at least 80% of the best
// one's common words), grouped with their 10 best covisible keyframes; the best keyframe of
// every group whose accumulated score exceeds 75% of the best group's. Best first (ORB-SLAM2's
// DetectRelocalizationCandidates / DetectLoopCandidates). `lock` holds `map`.
std::vector<map::KeyFramePtr> grouped_candidates(const map::MapGuard& lock, const map::Map& map, const place::BowVector& bow,
                                                 const place::QueryOptions& query);

// Relocalization: grouped_candidates() of keyframes sharing >= 80% of the best common words.
std::vector<map::KeyFramePtr> relocalization_candidates(const map::MapGuard& lock, const map::Map& map, const place::BowVector& bow);

}  // namespace darkslam::slam
