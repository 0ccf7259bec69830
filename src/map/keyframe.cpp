#include "map/keyframe.h"

#include <algorithm>
#include <stdexcept>

#include <fmt/format.h>

namespace darkslam::map {

KeyFrame::KeyFrame(uint64_t id, size_t frame_index, int64_t t_ns,
                   std::shared_ptr<const feature::FrameFeatures> features, const SE3& T_c_w)
    : id_(id), frame_index_(frame_index), t_ns_(t_ns), features_(std::move(features)), T_c_w_(T_c_w) {
  points_.resize(features_->keypoints.size());
}

void KeyFrame::erase_point(const MapPoint* p) {
  for (auto& q : points_)
    if (q.get() == p) q.reset();
}

int KeyFrame::n_tracked_points(int min_observations) const {
  int n = 0;
  for (const auto& p : points_) n += p && !p->bad() && p->n_observations() >= min_observations;
  return n;
}

void KeyFrame::sort_connections() {
  ordered_.clear();
  for (const auto& [kf, w] : connections_) ordered_.emplace_back(w, kf);
  std::sort(ordered_.begin(), ordered_.end(), [](const auto& a, const auto& b) {
    return a.first != b.first ? a.first > b.first : a.second.id() < b.second.id();
  });
}

void KeyFrame::add_connection(KeyFrame* kf, int weight) {
  connections_[kf] = weight;
  sort_connections();
}

void KeyFrame::erase_connection(KeyFrame* kf) {
  const auto it = connections_.find(kf);
  if (it == connections_.end()) return;
  connections_.erase(it);
  sort_connections();
}

void KeyFrame::update_connections(int min_weight) {
  KeyFrameMap<int> counter;
  for (const auto& p : points_) {
    if (!p || p->bad()) continue;
    for (const auto& [kf, idx] : p->observations()) {
      if (kf != this && !kf->bad()) ++counter[kf];
    }
  }
  if (counter.empty()) return;
  KeyFrame* best = nullptr;
  int best_w = 0;
  KeyFrameMap<int> links;
  for (const auto& [kf, w] : counter) {
    if (w > best_w || (w == best_w && best && kf->id() < best->id())) best = kf, best_w = w;
    if (w >= min_weight) links[kf] = w;
  }
  if (links.empty()) links[best] = best_w;
  for (auto& [kf, w] : links) kf->add_connection(this, w);
  // Links that fell below the threshold are dropped on both sides.
  for (auto& [kf, w] : connections_)
    if (!links.count(kf)) kf->erase_connection(this);
  connections_ = KeyFrameLinkMap<int>(links.begin(), links.end());
  sort_connections();
  if (!parent_ && !root_ && best && best->id() < id_) set_parent(best);
}

std::vector<KeyFrame*> KeyFrame::best_covisibles(size_t n) const {
  std::vector<KeyFrame*> out;
  for (const auto& [w, kf] : ordered_) {
    if (out.size() >= n) break;
    if (!kf->bad()) out.push_back(kf);
  }
  return out;
}

std::vector<KeyFrame*> KeyFrame::covisibles_with_weight(int min_weight) const {
  std::vector<KeyFrame*> out;
  for (const auto& [w, kf] : ordered_) {
    if (w < min_weight) break;
    if (!kf->bad()) out.push_back(kf);
  }
  return out;
}

int KeyFrame::weight(KeyFrame* kf) const {
  const auto it = connections_.find(kf);
  return it == connections_.end() ? 0 : it->second;
}

void KeyFrame::set_parent(KeyFrame* parent) {
  if (parent_) parent_->erase_child(this);
  parent_ = parent;
  if (parent_) {
    parent_->children_.insert(this);
    root_ = false;
  }
}

void KeyFrame::erase_child(const KeyFrame* child) {
  if (const auto it = children_.find(child); it != children_.end()) children_.erase(it);
}

void KeyFrame::set_bad() {
  if (bad_ || root_ || !parent_) return;
  for (auto& [kf, w] : connections_) kf->erase_connection(this);
  connections_.clear();
  ordered_.clear();
  for (size_t i = 0; i < points_.size(); ++i) {
    if (points_[i]) points_[i]->erase_observation(this);
  }
  // Children join the tree again through their best covisible keyframe that is still in it,
  // else through this keyframe's parent (keeps the spanning tree connected).
  KeyFrame* grand = parent_;
  for (KeyFrame* child : KeyFrameSet(children_.begin(), children_.end())) {
    KeyFrame* new_parent = grand;
    for (KeyFrame* cand : child->best_covisibles(10)) {
      if (cand != this && !cand->bad() && cand->id() < child->id()) {
        new_parent = cand;
        break;
      }
    }
    child->set_parent(new_parent);
  }
  parent_->erase_child(this);
  T_c_parent_ = T_c_w_ * parent_->T_c_w_.inverse();
  bad_ = true;
  release_payload();
}

void KeyFrame::release_payload() {
  // An empty feature set with the same pyramid and bounds stands in: a late reader finds no
  // keypoint rather than freed memory (features_in_area on it returns nothing).
  auto stub = std::make_shared<feature::FrameFeatures>();
  stub->levels = features_->levels;
  stub->bounds = features_->bounds;
  stub->descriptors = cv::Mat(0, 32, CV_8U);
  features_ = std::move(stub);
  points_ = {};  // also frees the culled points that only this keyframe still held
  bow_ = {};
  bow_groups_ = std::make_shared<const feature::FeatureGroups>();
  has_bow_ = false;
}

void KeyFrame::move_to_world(const Sim3& S_w_new) {
  T_c_w_ = (Sim3(T_c_w_) * S_w_new).to_se3();
  // Relative poses keep their rotation; lengths scale by 1 / S_w_new's scale.
  T_c_parent_ = SE3(T_c_parent_.quat(), T_c_parent_.translation() / S_w_new.scale());
}

double KeyFrame::median_depth() const {
  std::vector<double> depths;
  for (const auto& p : points_) {
    if (p && !p->bad()) depths.push_back((T_c_w_ * p->position()).z());
  }
  if (depths.empty()) return 0;
  std::nth_element(depths.begin(), depths.begin() + static_cast<long>(depths.size() / 2), depths.end());
  return depths[depths.size() / 2];
}

}  // namespace darkslam::map

namespace darkslam::map {
KeyFrameLink::KeyFrameLink(KeyFrame* kf) : raw_(kf), id_(kf ? kf->id() : 0) {
  if (!kf) return;
  weak_ = kf->weak_from_this();
  if (weak_.expired()) throw std::logic_error(fmt::format("keyframe {}: linked while no shared_ptr owns it", id_));
}

KeyFrame* KeyFrameLink::operator->() const {
  KeyFrame* kf = get();
  if (!kf) throw std::logic_error(fmt::format("keyframe {}: a graph link to a freed keyframe", id_));
  return kf;
}

bool KeyFrameOrder::operator()(const KeyFrame* a, const KeyFrame* b) const { return a->id() < b->id(); }
bool KeyFrameOrder::operator()(const KeyFrameLink& a, const KeyFrame* b) const { return a.id() < b->id(); }
bool KeyFrameOrder::operator()(const KeyFrame* a, const KeyFrameLink& b) const { return a->id() < b.id(); }
}  // namespace darkslam::map
