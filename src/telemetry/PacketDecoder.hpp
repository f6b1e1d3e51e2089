// Packet decoder: bytes of one CCSDS packet to a science, sun-pulse, attitude or FGM vector packet
// (ICD 2-8, 10).
#pragma once

#include <cstdint>
#include <optional>
#include <span>

#include "telemetry/ApidMap.hpp"
#include "telemetry/Packets.hpp"

namespace staff::telemetry {

// Outcome of decoding one packet: which kind it was, or why it was rejected.
struct DecodeStatus {
  bool ok = false;
  PacketKind kind = PacketKind::kScience;    // valid when ok
  RejectReason reason = RejectReason::kCrc;  // valid when !ok
  bool nonzeroPadding = false;               // ok, but a half-used last octet had non-zero pad bits
};

// Parses the primary header from the first 6 octets (caller guarantees them).
PrimaryHeader parsePrimaryHeader(const std::uint8_t* p);
// The fixed fields of ICD 2 hold: version 0, type 0, secondary header 1, sequence flags 3.
bool primaryHeaderFixedFieldsValid(const PrimaryHeader& h);

// The checks of a packet that need neither the configuration nor any state, in the decoder's own
// order (the same reason as decode() would give): at least a primary header (else kLength), its
// fixed fields (kHeader), the length field against the octets and the smallest packet (kLength),
// the CRC (kCrc, ICD 7). nullopt when all hold. Cheap enough for staffd's input threads, which
// shed malformed input with it before copying it into a queue (docs/operations.md, "Memory").
std::optional<RejectReason> checkFraming(std::span<const std::uint8_t> bytes);

// Decodes the component blocks of a science packet. `blocks` holds exactly the three blocks.
// Returns kDecodedRange when a count leaves 0..65535, else ok. Exposed for the benchmark.
DecodeStatus decodeScienceBlocks(std::span<const std::uint8_t> blocks, Compression c, int shift,
                                 int n, SciencePacket& out);

// Stateless apart from its reusable output storage; one decoder per thread.
class PacketDecoder {
 public:
  explicit PacketDecoder(ApidMap map);

  // Decodes exactly one packet. Never throws and never reads outside `bytes`. On success the
  // matching accessor below holds the packet until the next call.
  DecodeStatus decode(std::span<const std::uint8_t> bytes);

  const SciencePacket& science() const { return science_; }
  const SunPulsePacket& sunPulse() const { return sunPulse_; }
  const AttitudePacket& attitude() const { return attitude_; }
  const FgmPacket& fgm() const { return fgm_; }
  const ApidMap& apidMap() const { return map_; }

 private:
  // One per packet kind, called by decode() once framing, APID, kind octet and spacecraft are
  // checked: `d` is the packet data field, `crcAt` the offset of the CRC in the packet.
  struct Common {
    PrimaryHeader header;
    core::CucTime cuc;
    std::uint8_t spacecraft;
  };
  DecodeStatus decodeSunPulse(std::span<const std::uint8_t> bytes, const Common& c);
  DecodeStatus decodeAttitude(std::span<const std::uint8_t> bytes, const Common& c);
  DecodeStatus decodeScience(std::span<const std::uint8_t> bytes, const Common& c);
  DecodeStatus decodeFgm(std::span<const std::uint8_t> bytes, const Common& c);

  ApidMap map_;              // APID -> spacecraft and kind
  SciencePacket science_;    // last decoded science packet (vectors keep their capacity)
  SunPulsePacket sunPulse_;  // last decoded sun pulse
  AttitudePacket attitude_;  // last decoded attitude
  FgmPacket fgm_;            // last decoded FGM vector packet (vectors keep their capacity)
};

}  // namespace staff::telemetry
