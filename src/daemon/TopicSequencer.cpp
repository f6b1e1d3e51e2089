// Per-topic sequence numbers.
#include "daemon/TopicSequencer.hpp"

namespace staff::transport {

std::uint64_t TopicSequencer::next(std::string_view topic) {
  std::lock_guard lock(mutex_);
  auto it = next_.find(topic);
  if (it == next_.end()) it = next_.emplace(std::string(topic), 0).first;
  return it->second++;
}

void TopicSequencer::restore(std::string_view topic, std::uint64_t next) {
  std::lock_guard lock(mutex_);
  auto it = next_.find(topic);
  if (it == next_.end()) it = next_.emplace(std::string(topic), 0).first;
  if (it->second < next) it->second = next;
}

std::uint64_t TopicSequencer::peek(std::string_view topic) const {
  std::lock_guard lock(mutex_);
  auto it = next_.find(topic);
  return it == next_.end() ? 0 : it->second;
}

}  // namespace staff::transport
