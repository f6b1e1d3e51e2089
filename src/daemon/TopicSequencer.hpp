// Per-topic sequence numbers for message headers (header.sequence: +1 per message from 0).
#pragma once

#include <cstdint>
#include <map>
#include <mutex>
#include <string>
#include <string_view>

namespace staff::transport {

// Stores the next sequence number of every topic seen. Thread-safe (one mutex): the daemon's
// producers of different topics may share one.
class TopicSequencer {
 public:
  // The sequence number for the next message on `topic`: 0, 1, 2, ... per topic.
  std::uint64_t next(std::string_view topic);
  // What next() would return, without taking it.
  std::uint64_t peek(std::string_view topic) const;
  // Makes next(topic) return at least `next` (a restart continuing a run, docs/journal.md).
  void restore(std::string_view topic, std::uint64_t next);

 private:
  mutable std::mutex mutex_;
  std::map<std::string, std::uint64_t, std::less<>> next_;  // topic -> next sequence number
};

}  // namespace staff::transport
