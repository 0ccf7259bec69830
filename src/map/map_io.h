// Saving and loading a map: a versioned binary file that holds everything tracking and mapping
// need to continue in the map (keyframes with all their features, map points with their
// observations and derived fields, the covisibility graph as it was, the spanning tree and the
// next ids), tied to the camera and the vocabulary it was built with.
//
// File layout (all numbers little-endian):
//   0   "DSLAMMAP"           magic, 8 bytes
//   8   u32 version          kMapFormatVersion
//   12  u64 payload bytes    P
//   20  payload              P bytes (sections below, in this order)
//   20+P u32 crc32           zlib CRC-32 of bytes [8, 20 + P): version, size and payload
// Payload:
//   identity  vocabulary crc32 (u32) and word count (u64), both 0 for a map built without one;
//             camera fx fy cx cy k1 k2 p1 p2 k3 (f64), width height (u32); the saved map's id
//             (i32), next keyframe id, next point id (u64)
//   keyframes u64 count, then per keyframe: id, frame index (u64), stamp (i64 ns), T_c_w as
//             quaternion w x y z and translation (7 f64), spanning-tree parent id (u64, all ones
//             for none), pyramid levels (u32) and scale factor (f64), undistorted image bounds
//             (4 f64), u32 keypoint count N, N keypoints (x y size angle response f32, octave
//             class_id i32), N undistorted points (2 f64), N x 32 descriptor bytes, the keypoint
//             -> map point links (u32 count, then index u32, point id u64), the covisibility
//             links (u32 count, then keyframe id u64, weight i32)
//   points    u64 count, then per point: id, first keyframe id (u64), position (3 f64),
//             representative descriptor (32 bytes), mean viewing direction (3 f64), raw min and
//             max detection distance (2 f64), times visible and found (2 i32), reference keyframe
//             id (u64, all ones for none), observations (u32 count, then keyframe id u64,
//             keypoint index u32)
// The covisibility weights are stored, not recounted, so a loaded map is the saved one; the
// keyframes' bags of words are not stored: the loader recomputes them from the descriptors with
// the run's vocabulary (which must be the one the map was built with) and fills the map's
// keyframe database. Only keyframes and points in the map are saved (not those retired).
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "geometry/camera.h"
#include "map/map.h"
#include "place/vocabulary.h"

namespace darkslam::map {

inline constexpr uint32_t kMapFormatVersion = 1;

// What a map file says about itself.
struct MapFileInfo {
  uint32_t version = 0;
  uint32_t vocabulary_checksum = 0;  // 0: built without a vocabulary
  uint64_t vocabulary_words = 0;
  io::CameraParams camera;           // intrinsics, distortion and image size (fps, rgb not stored)
  int map_id = -1;                   // the id the map had when it was saved
  size_t keyframes = 0;
  size_t points = 0;
  size_t bytes = 0;                  // file size
};

struct MapLoadOptions {
  // The id the loaded map takes in this run.
  int map_id = 0;
  // The run's vocabulary (nullptr: none). It must be the one the map was built with.
  const place::Vocabulary* vocabulary = nullptr;
  // Called for every keyframe before it enters the map, to set its bag of words (so the map's
  // keyframe database is filled); unset: keyframes get no bag of words.
  std::function<void(KeyFrame&)> compute_bow;
  // false: take the map whatever camera and vocabulary it was built with (`camera` and
  // `vocabulary` are then not compared; for readers that only draw it, the web viewer).
  bool check_identity = true;
};

// The bytes of a map file (`lock` holds `map`).
std::vector<uint8_t> serialize_map(const MapGuard& lock, const Map& map, const geometry::PinholeCamera& camera,
                                   const place::Vocabulary* vocabulary);
// Writes the map atomically (temporary file + rename); locks the map while serializing.
// Returns the file size. Error naming the file on failure.
size_t save_map(const std::filesystem::path& file, const Map& map, const geometry::PinholeCamera& camera,
                const place::Vocabulary* vocabulary);

// Parses the bytes of a map file; `name` is used in messages. Error naming it and what is wrong
// for a foreign, truncated, corrupt or newer-version file, a map built for another camera
// (intrinsics, distortion or image size) or with another vocabulary (or with one when the run
// has none, or the other way round).
std::shared_ptr<Map> deserialize_map(std::span<const uint8_t> bytes, const std::string& name,
                                     const geometry::PinholeCamera& camera, const MapLoadOptions& options,
                                     MapFileInfo* info = nullptr);
// Reads and parses a file (Error for a missing or unreadable one, and as deserialize_map).
std::shared_ptr<Map> load_map(const std::filesystem::path& file, const geometry::PinholeCamera& camera,
                              const MapLoadOptions& options, MapFileInfo* info = nullptr);

}  // namespace darkslam::map
