// Time index of a replayed file.
#include "journal/ReplayTimeIndex.hpp"

#include <algorithm>

namespace staff::transport {

void ReplayTimeIndex::add(std::uint64_t offset, core::Tt2000Ns t) {
  if (!entries_.empty() && offset < indexedEnd_) return;  // read before (a seek back, a loop)
  indexedEnd_ = offset + 1;
  if (entries_.empty()) {
    entries_.push_back(Entry{offset, t, t, true});
  } else if (t - entries_.back().time >= strideNs_) {
    entries_.push_back(Entry{offset, *latest_, t, false});
    if (entries_.size() > kMaxEntries) {
      // Thin: keep the first and every other entry after it, and double the stride.
      std::size_t kept = 1;
      for (std::size_t i = 2; i < entries_.size(); i += 2) entries_[kept++] = entries_[i];
      entries_.resize(kept);
      strideNs_ *= 2;
    }
  }
  latest_ = latest_ ? std::max(*latest_, t) : t;
}

std::optional<std::uint64_t> ReplayTimeIndex::seekOffset(core::Tt2000Ns t) const {
  if (entries_.empty() || t > *latest_) return std::nullopt;
  // The last entry with latestBefore < t (the first entry has nothing before it: always usable).
  auto it = std::partition_point(entries_.begin() + 1, entries_.end(),
                                 [t](const Entry& e) { return e.latestBefore < t; });
  return std::prev(it)->offset;
}

}  // namespace staff::transport
