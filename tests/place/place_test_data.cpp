#include "place_test_data.h"

#include <algorithm>
#include <map>
#include <mutex>
#include <numeric>

#include <opencv2/imgcodecs.hpp>

#include "feature/orb_extractor.h"
#include "geometry/camera.h"
#include "io/dataset.h"
#include "support/test_support.h"

namespace darkslam::test {

cv::Mat random_rows(int n, std::mt19937_64& rng) {
  cv::Mat out(n, 32, CV_8U);
  std::uniform_int_distribution<int> byte(0, 255);
  for (int r = 0; r < n; ++r) {
    for (int c = 0; c < 32; ++c) out.at<uint8_t>(r, c) = static_cast<uint8_t>(byte(rng));
  }
  return out;
}

cv::Mat perturbed(const cv::Mat& row, int bits, std::mt19937_64& rng) {
  cv::Mat out = row.clone();
  std::vector<int> order(256);
  std::iota(order.begin(), order.end(), 0);
  std::shuffle(order.begin(), order.end(), rng);
  for (int i = 0; i < bits; ++i) {
    const int b = order[static_cast<size_t>(i)];
    out.at<uint8_t>(0, b / 8) = static_cast<uint8_t>(out.at<uint8_t>(0, b / 8) ^ (1u << (b % 8)));
  }
  return out;
}

ClusteredSet clustered(const cv::Mat& centres, int members, int bits, std::mt19937_64& rng) {
  ClusteredSet s;
  s.centres = centres;
  std::vector<cv::Mat> rows;
  for (int c = 0; c < centres.rows; ++c) {
    for (int m = 0; m < members; ++m) {
      rows.push_back(perturbed(centres.row(c), bits, rng));
      s.cluster_of.push_back(c);
    }
  }
  cv::vconcat(rows, s.descriptors);
  return s;
}

std::filesystem::path shipped_vocabulary() { return source_dir() / "data" / "vocab" / "darkslam_k10_L5.dsv"; }

feature::FrameFeatures rpy_features(size_t index) {
  static std::mutex mutex;
  static std::map<size_t, feature::FrameFeatures> cache;
  std::lock_guard lock(mutex);
  if (auto it = cache.find(index); it != cache.end()) return it->second;
  const std::filesystem::path root = shared_dir() / "data" / "tum_fr1_rpy";
  if (shared_dir().empty()) return {};
  static auto dataset = io::open_tum(root, {});
  const cv::Mat image = cv::imread((root / dataset->entries().at(index).relative_path).string(), cv::IMREAD_GRAYSCALE);
  feature::OrbExtractor extractor;
  std::vector<cv::KeyPoint> keypoints;
  cv::Mat descriptors;
  extractor.extract(image, keypoints, descriptors);
  io::CameraParams c = dataset->camera().value();
  if (c.width == 0) c.width = image.cols, c.height = image.rows;
  auto f = feature::FrameFeatures::build(std::move(keypoints), descriptors, extractor.levels(),
                                         geometry::PinholeCamera(c));
  cache.emplace(index, f);
  return f;
}

}  // namespace darkslam::test
