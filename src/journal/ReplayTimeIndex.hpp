// The time index of a replayed file: packet times to the byte offsets to read from for a seek.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <vector>

#include "core/Time.hpp"

namespace staff::transport {

// Stores sparse entries (offset of a packet, the latest trusted packet time before that offset),
// made as the replay reads the file: one at the first packet, then one whenever the packets' time
// has advanced by the stride since the last entry. Both members only grow along the file, so the
// entry to start a seek to time T from is the last one whose latest time before it is < T: no
// packet of time >= T lies before it (packets that interleave slightly out of time order included),
// and reading from there, skipping packets older than T, finds all of them. Memory is bounded:
// past kMaxEntries the stride doubles and every other entry goes (a year of 1 s packets fits).
// Offsets read twice (a second pass, a seek back) add nothing. Not thread-safe.
class ReplayTimeIndex {
 public:
  static constexpr std::size_t kMaxEntries = 1u << 16;
  static constexpr core::Tt2000Ns kInitialStrideNs = core::kNsPerSecond;

  // A packet of trusted time `t` starts at `offset` (call in file order on the first reading).
  void add(std::uint64_t offset, core::Tt2000Ns t);
  // The offset to read from for packets of time >= t; nullopt when the index cannot say (no
  // packet indexed yet, or t is after everything read so far: skip forward instead).
  std::optional<std::uint64_t> seekOffset(core::Tt2000Ns t) const;
  // The latest trusted time indexed (nullopt before the first packet).
  std::optional<core::Tt2000Ns> latest() const { return latest_; }
  std::size_t size() const { return entries_.size(); }
  core::Tt2000Ns strideNs() const { return strideNs_; }

 private:
  struct Entry {
    std::uint64_t offset = 0;         // a packet's first octet
    core::Tt2000Ns latestBefore = 0;  // latest trusted time of the packets before it
    core::Tt2000Ns time = 0;          // its own time (the stride is measured from it)
    bool first = false;               // the first packet: nothing before it
  };
  std::vector<Entry> entries_;  // by offset (and latestBefore), at most kMaxEntries
  core::Tt2000Ns strideNs_ = kInitialStrideNs;
  std::optional<core::Tt2000Ns> latest_;  // latest trusted time of everything indexed
  std::uint64_t indexedEnd_ = 0;          // offset past the last packet indexed
};

}  // namespace staff::transport
