// libFuzzer target for the raw packet file reader: arbitrary bytes as a file, read through
// RawFileReader over an istringstream, every candidate then offered to a TelemetryFrontEnd. Every
// input octet must be accounted for exactly once: skipped or inside a returned candidate.
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <span>
#include <sstream>
#include <string>
#include <vector>

#include "core/Error.hpp"
#include "telemetry/PacketDecoder.hpp"
#include "telemetry/RawFileReader.hpp"
#include "telemetry/TelemetryFrontEnd.hpp"

using namespace staff::telemetry;

namespace {
// Built once: ApidMap::defaults() validates and names every entry (strings).
const ApidMap& defaultApids() {
  static const ApidMap m = ApidMap::defaults();
  return m;
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::istringstream in(std::string(reinterpret_cast<const char*>(data), size));
  RawFileReader reader(in);
  TelemetryFrontEnd fe(defaultApids());
  std::vector<FrontEndItem> out;
  std::span<const std::uint8_t> packet;
  std::uint64_t offset = 0;
  std::uint64_t packetBytes = 0;
  std::uint64_t gapBytes = 0;  // octets between candidates, and before the first
  std::uint64_t position = 0;  // end of the previous candidate
  std::uint64_t candidates = 0;
  while (reader.next(packet, offset)) {
    STAFF_ASSERT(offset >= position, "candidates come in file order without overlap");
    STAFF_ASSERT(offset + packet.size() <= size, "a candidate lies inside the input");
    STAFF_ASSERT(packet.size() >= kMinPacketSize, "a candidate has the minimum packet size");
    const PrimaryHeader h = parsePrimaryHeader(packet.data());
    STAFF_ASSERT(primaryHeaderFixedFieldsValid(h), "a candidate has the fixed header values");
    STAFF_ASSERT(h.totalLength() == packet.size(), "a candidate is as long as its length field");
    STAFF_ASSERT(std::equal(packet.begin(), packet.end(), data + offset), "candidate is the input");
    gapBytes += offset - position;
    position = offset + packet.size();
    packetBytes += packet.size();
    ++candidates;
    out.clear();
    fe.push(packet, out);
  }
  gapBytes += size - position;
  out.clear();
  fe.flush(out);

  const RawReadStats& s = reader.stats();
  STAFF_ASSERT(!reader.inputError(), "an istringstream never fails");
  STAFF_ASSERT(s.bytesRead == size, "the reader reads the whole input");
  STAFF_ASSERT(s.skippedBytes + packetBytes == s.bytesRead, "skipped + packet bytes == bytes read");
  STAFF_ASSERT(s.skippedBytes == gapBytes, "skipped bytes are exactly those between candidates");
  STAFF_ASSERT(s.truncatedTailBytes <= s.skippedBytes, "the truncated tail is part of the skipped");
  STAFF_ASSERT(s.packets == candidates, "packets counted once each");
  STAFF_ASSERT((s.skippedBytes == 0) == (s.resyncs == 0), "every skipped run is one resync");
  // Framing work is linear: at most 4 CRCs where the reader stands (the packet and up to three
  // confirming ones), plus one per octet of the end-of-input scans, which never overlap.
  STAFF_ASSERT(s.crcChecks <= 5 * static_cast<std::uint64_t>(size) + 4, "framing work is linear");
  const FrontEndCounters& c = fe.counters();
  STAFF_ASSERT(c.packets == candidates, "every candidate reaches the front end");
  std::uint64_t accepted = 0;
  for (const std::uint64_t a : c.accepted) accepted += a;
  STAFF_ASSERT(accepted + c.rejectedTotal() == c.packets, "accepted + rejected == offered");
  STAFF_ASSERT(c.rejected[static_cast<std::size_t>(RejectReason::kHeader)] == 0,
               "the reader returns no candidate with a bad fixed header");
  return 0;
}
