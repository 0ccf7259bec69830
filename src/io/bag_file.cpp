#include "io/bag_file.h"

#include <fmt/format.h>
#include <rosbag/view.h>

#include <algorithm>
#include <map>

#include "common/error.h"
#include "io/text.h"

namespace fs = std::filesystem;

namespace darkslam::io {
namespace bag_detail {

std::unique_ptr<rosbag::Bag> open_for_reading(const fs::path& file) {
  require_exists(file, "bag");
  std::error_code ec;
  if (!fs::is_regular_file(file, ec)) fail("bag {} is not a file", file.string());
  auto bag = std::make_unique<rosbag::Bag>();
  try {
    bag->open(file.string(), rosbag::bagmode::Read);
  } catch (const rosbag::BagUnindexedException&) {
    fail("bag {} is not indexed (a recording that was cut off?): run 'rosbag reindex {}' first", file.string(),
         file.string());
  } catch (const std::exception& e) {
    fail("{} is not a ROS 1 bag (rosbag_storage: {})", file.string(), e.what());
  }
  return bag;
}

std::vector<BagTopic> topics(const rosbag::Bag& bag) {
  rosbag::View view(bag);
  std::map<std::string, BagTopic> by_name;
  for (const rosbag::ConnectionInfo* c : view.getConnections()) {
    BagTopic& t = by_name[c->topic];
    t.name = c->topic;
    t.type = c->datatype;
  }
  for (auto& [name, t] : by_name) {
    t.messages = rosbag::View(bag, rosbag::TopicQuery(name)).size();
  }
  std::vector<BagTopic> out;
  for (auto& [name, t] : by_name) out.push_back(t);
  return out;
}

std::string describe(const std::vector<BagTopic>& topics) {
  if (topics.empty()) return "none";
  std::string out;
  for (const BagTopic& t : topics) {
    if (!out.empty()) out += ", ";
    out += fmt::format("{} ({}, {} messages)", t.name, t.type, t.messages);
  }
  return out;
}

BagTopic pick_topic(const fs::path& file, const std::vector<BagTopic>& topics, const std::string& wanted,
                    const std::vector<std::string>& types, const std::string& what) {
  auto of_type = [&](const BagTopic& t) { return std::find(types.begin(), types.end(), t.type) != types.end(); };
  std::string type_list;
  for (const auto& t : types) type_list += (type_list.empty() ? "" : " or ") + t;
  if (!wanted.empty()) {
    for (const BagTopic& t : topics) {
      if (t.name != wanted) continue;
      if (!of_type(t)) fail("topic {} of bag {} is {}, not {}", wanted, file.string(), t.type, type_list);
      return t;
    }
    fail("bag {} has no topic {} (its topics: {})", file.string(), wanted, describe(topics));
  }
  std::vector<BagTopic> candidates;
  std::copy_if(topics.begin(), topics.end(), std::back_inserter(candidates), of_type);
  if (candidates.empty()) fail("bag {} has no {} topic ({}); its topics: {}", file.string(), what, type_list, describe(topics));
  if (candidates.size() > 1) {
    fail("bag {} has {} {} topics: {}; name one (bag:{}:TOPIC, --topic)", file.string(), candidates.size(), what,
         describe(candidates), file.string());
  }
  return candidates.front();
}

}  // namespace bag_detail

std::vector<BagTopic> list_bag_topics(const fs::path& file) {
  auto bag = bag_detail::open_for_reading(file);
  return bag_detail::topics(*bag);
}

}  // namespace darkslam::io
