// A link of the map's graphs to a keyframe: the covisibility graph, the spanning tree, loop
// edges, and a point's observations and reference keyframe (Mur-Artal et al. 2015, Sec. III-D).
//
// A link holds its keyframe weakly: it never keeps a keyframe alive once its map dropped it, and
// it cannot dangle. Culling unlinks a keyframe from all of them (KeyFrame::set_bad) before the map
// frees it; a link that outlived its keyframe anyway reads as null (get()), and dereferencing it
// throws instead of reading freed memory. Links order by the keyframe's id, which they keep, so
// that containers of them iterate the same way in every run.
//
// Locking: as the graph, under the owning map's mutex. A raw KeyFrame* from a link is valid while
// the lock is held (the map owns every linked keyframe).
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <set>

namespace darkslam::map {

class KeyFrame;

class KeyFrameLink {
 public:
  KeyFrameLink() = default;
  // kf must be owned by a std::shared_ptr (every keyframe of a map is), or null.
  KeyFrameLink(KeyFrame* kf);  // NOLINT(google-explicit-constructor): links stand where pointers did

  // The keyframe, or null for an empty link or a keyframe already freed.
  KeyFrame* get() const { return raw_ && !weak_.expired() ? raw_ : nullptr; }
  operator KeyFrame*() const { return get(); }  // NOLINT(google-explicit-constructor)
  // Throws std::logic_error on a link to a freed keyframe (a graph invariant broken).
  KeyFrame* operator->() const;
  KeyFrame& operator*() const { return *operator->(); }
  uint64_t id() const { return id_; }

 private:
  std::weak_ptr<KeyFrame> weak_;
  KeyFrame* raw_ = nullptr;
  uint64_t id_ = 0;
};

// Orders keyframes and links by id, so that iterating a container of keyframes (and every tie
// broken by that order) is the same from run to run, whatever the heap addresses. Transparent:
// a container of links is searched with a raw pointer.
struct KeyFrameOrder {
  using is_transparent = void;
  bool operator()(const KeyFrame* a, const KeyFrame* b) const;
  bool operator()(const KeyFrameLink& a, const KeyFrameLink& b) const { return a.id() < b.id(); }
  bool operator()(const KeyFrameLink& a, const KeyFrame* b) const;
  bool operator()(const KeyFrame* a, const KeyFrameLink& b) const;
};

// Containers of raw pointers: for what one call collects under the map lock.
template <class T>
using KeyFrameMap = std::map<KeyFrame*, T, KeyFrameOrder>;
using KeyFrameSet = std::set<KeyFrame*, KeyFrameOrder>;
// Containers of links: for what the map's keyframes and points keep between calls.
template <class T>
using KeyFrameLinkMap = std::map<KeyFrameLink, T, KeyFrameOrder>;
using KeyFrameLinkSet = std::set<KeyFrameLink, KeyFrameOrder>;

}  // namespace darkslam::map
