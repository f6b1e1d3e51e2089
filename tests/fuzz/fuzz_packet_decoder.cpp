// libFuzzer target for the packet parser: arbitrary bytes through PacketDecoder::decode (checked
// against the bitwise reference decoder) and, split into packets at their length fields, through
// TelemetryFrontEnd::push, whose counters must add up.
#include <cstddef>
#include <cstdint>
#include <map>
#include <span>
#include <tuple>
#include <vector>

#include "core/Error.hpp"
#include "telemetry/Crc16.hpp"
#include "telemetry/PacketDecoder.hpp"
#include "telemetry/ReferenceDecoder.hpp"
#include "telemetry/TelemetryFrontEnd.hpp"

namespace {

using namespace staff::telemetry;

// Built once: ApidMap::defaults() validates and names every entry (strings), a cost per
// execution that told nothing about the input.
const ApidMap& defaultApids() {
  static const ApidMap m = ApidMap::defaults();
  return m;
}

// Checks one decode result against the reference: the science fast path must agree with the
// bitwise decoder on every count, flag, padding and range verdict.
void checkAgainstReference(PacketDecoder& decoder, std::span<const std::uint8_t> bytes) {
  const DecodeStatus st = decoder.decode(bytes);
  if (!st.ok) {
    STAFF_ASSERT(static_cast<std::size_t>(st.reason) < kRejectReasonCount, "reason in range");
    STAFF_ASSERT(st.reason != RejectReason::kDuplicate && st.reason != RejectReason::kLate &&
                     st.reason != RejectReason::kTimeOutlier,
                 "the stateless decoder never says duplicate, late or time_outlier");
  } else {
    STAFF_ASSERT(bytes.size() >= kMinPacketSize, "accepted packet has the minimum size");
    STAFF_ASSERT(
        crc16CcittFalse(bytes.first(bytes.size() - 2)) == readBe16(&bytes[bytes.size() - 2]),
        "accepted packet has a good CRC");
  }
  // An FGM packet (ICD 10) can be block_length too: only science packets reach the blocks.
  const bool scienceBlocksReached =
      st.ok ? st.kind == PacketKind::kScience
            : ((st.reason == RejectReason::kBlockLength ||
                st.reason == RejectReason::kDecodedRange) &&
               bytes[kPrimaryHeaderSize + 6] == static_cast<std::uint8_t>(PacketKind::kScience));
  if (!scienceBlocksReached) return;
  const std::uint8_t* d = bytes.data() + kPrimaryHeaderSize;
  const auto c = static_cast<Compression>(d[9]);
  const int q = d[10];
  const int n = readBe16(d + 11);
  const auto blocks =
      bytes.subspan(kPrimaryHeaderSize + 13, bytes.size() - kPrimaryHeaderSize - 13 - 2);
  const reference::Blocks ref = reference::decodeBlocks(blocks, c, q, n);
  if (!ref.blockLengthOk) {
    STAFF_ASSERT(!st.ok && st.reason == RejectReason::kBlockLength, "block length verdict agrees");
    return;
  }
  if (!ref.inRange) {
    STAFF_ASSERT(!st.ok && st.reason == RejectReason::kDecodedRange,
                 "decoded range verdict agrees");
    return;
  }
  STAFF_ASSERT(st.ok, "the reference decodes what the decoder rejected");
  const SciencePacket& p = decoder.science();
  STAFF_ASSERT(p.n == n && p.flags == ref.flags, "flags agree with the reference");
  STAFF_ASSERT(st.nonzeroPadding == ref.nonzeroPadding, "padding verdict agrees");
  for (int comp = 0; comp < 3; ++comp) {
    STAFF_ASSERT(p.counts[comp].size() == static_cast<std::size_t>(n), "n counts per component");
    for (int k = 0; k < n; ++k) {
      STAFF_ASSERT(p.counts[comp][k] == ref.counts[comp][k], "counts agree with the reference");
    }
  }
}

// Splits the input into packets at their length fields (the last one cut at the end of input).
std::vector<std::span<const std::uint8_t>> splitAtLengthFields(std::span<const std::uint8_t> in) {
  std::vector<std::span<const std::uint8_t>> out;
  std::size_t pos = 0;
  while (pos < in.size()) {
    std::size_t len = in.size() - pos;
    if (len >= kPrimaryHeaderSize) {
      const std::size_t total = parsePrimaryHeader(in.data() + pos).totalLength();
      if (total < len) len = total;
    }
    out.push_back(in.subspan(pos, len));
    pos += len;
  }
  return out;
}

// Offers packets to a front end and checks that every one is counted exactly once, that every held
// packet (re-ordering, a time candidate: ICD 8 v1.2) is decided exactly once later, and that what
// is released after the flush is exactly what was accepted.
void checkFrontEnd(const std::vector<std::span<const std::uint8_t>>& packets) {
  TelemetryFrontEnd fe(defaultApids());
  PacketDecoder shadow(defaultApids());  // tells the sample count of each taken packet
  std::vector<FrontEndItem> out;
  std::uint64_t acceptedSamples = 0, held = 0, resolved = 0;
  std::map<std::tuple<std::uint16_t, std::uint16_t, std::int64_t>, int>
      takenSamples;  // (apid, count, t0)
  auto settle = [&] {
    for (const PacketOutcome& r : fe.resolved()) {
      ++resolved;
      STAFF_ASSERT(r.taken && !r.held, "a verdict on a packet taken earlier");
      if (r.accepted && r.kind == PacketKind::kScience) {
        const auto it = takenSamples.find({r.apid, r.sequenceCount, r.time});
        STAFF_ASSERT(it != takenSamples.end(), "a packet accepted later was taken");
        acceptedSamples += static_cast<std::uint64_t>(it->second);
      }
    }
  };
  for (const auto& p : packets) {
    const PacketOutcome o = fe.push(p, out);
    STAFF_ASSERT(!o.held || o.taken, "a held packet was taken");
    STAFF_ASSERT(!o.accepted || o.taken, "an accepted packet was taken");
    if (o.taken && o.kind == PacketKind::kScience) {
      STAFF_ASSERT(shadow.decode(p).ok, "taken packet decodes");
      takenSamples[{o.apid, o.sequenceCount, o.time}] = shadow.science().n;
      if (o.accepted) acceptedSamples += shadow.science().n;
    }
    held += o.held ? 1 : 0;
    settle();
  }
  fe.flush(out);
  settle();
  STAFF_ASSERT(resolved == held, "every held packet is decided exactly once");
  const FrontEndCounters& c = fe.counters();
  std::uint64_t accepted = 0;
  for (const std::uint64_t a : c.accepted) accepted += a;
  STAFF_ASSERT(c.packets == packets.size(), "every packet offered is counted");
  STAFF_ASSERT(accepted + c.rejectedTotal() == c.packets, "accepted + rejected == offered");
  STAFF_ASSERT(fe.held() == 0, "flush releases every held packet");
  STAFF_ASSERT(out.size() == accepted, "every accepted packet is released once");
  STAFF_ASSERT(c.samples == acceptedSamples, "released samples are those of the accepted packets");
  STAFF_ASSERT(c.gaps < c.segments || c.segments == 0, "each stream's first segment is no gap");
  STAFF_ASSERT((c.segments == 0) == (c.accepted[0] == 0), "science packets make segments");
  std::uint64_t science = 0;
  for (const auto& item : out) science += std::holds_alternative<TrackedScience>(item) ? 1 : 0;
  STAFF_ASSERT(science == c.accepted[0], "released science packets are the accepted ones");
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::span<const std::uint8_t> in(data, size);
  PacketDecoder decoder(defaultApids());
  checkAgainstReference(decoder, in);  // the whole input as one packet

  const auto packets = splitAtLengthFields(in);
  checkFrontEnd(packets);

  // The same packets with their CRCs made good, so that mutations reach the checks behind the CRC.
  std::vector<std::vector<std::uint8_t>> fixed;
  for (const auto& p : packets) {
    std::vector<std::uint8_t> q(p.begin(), p.end());
    if (q.size() >= kPrimaryHeaderSize + kCrcSize) {
      const std::uint16_t crc = crc16CcittFalse(std::span(q).first(q.size() - kCrcSize));
      q[q.size() - 2] = static_cast<std::uint8_t>(crc >> 8);
      q[q.size() - 1] = static_cast<std::uint8_t>(crc);
    }
    fixed.push_back(std::move(q));
  }
  std::vector<std::span<const std::uint8_t>> fixedSpans;
  for (const auto& q : fixed) {
    fixedSpans.emplace_back(q);
    checkAgainstReference(decoder, q);
  }
  checkFrontEnd(fixedSpans);
  return 0;
}
