// Packet kinds, fields and rejection reasons of the DWP telemetry ICD (ICD 2-6, 8, 10).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string_view>
#include <vector>

#include "core/BitRate.hpp"
#include "core/QualityFlags.hpp"
#include "core/Time.hpp"

namespace staff::telemetry {

using core::BitRate;

inline constexpr std::size_t kPrimaryHeaderSize = 6;
inline constexpr std::size_t kSecondaryHeaderSize = 6;
inline constexpr std::size_t kCrcSize = 2;
// Largest packet the 16-bit data length field can describe: 6 + 65536 octets.
inline constexpr std::size_t kMaxPacketSize = kPrimaryHeaderSize + 65536;
// Smallest packet this ICD defines: headers, kind, spacecraft, CRC.
inline constexpr std::size_t kMinPacketSize =
    kPrimaryHeaderSize + kSecondaryHeaderSize + 2 + kCrcSize;
inline constexpr int kMaxSamplesPerPacket = 4096;
inline constexpr std::uint16_t kSequenceModulus = 16384;
inline constexpr std::size_t kSunPulsePacketSize =
    kPrimaryHeaderSize + kSecondaryHeaderSize + 1 + 1 + 4 + kCrcSize;
inline constexpr std::size_t kAttitudePacketSize =
    kPrimaryHeaderSize + kSecondaryHeaderSize + 1 + 1 + 8 + 8 + kCrcSize;
// Science packet: headers, kind, sc, rate, compression, shift, n (2), blocks, CRC.
inline constexpr std::size_t kScienceFixedSize =
    kPrimaryHeaderSize + kSecondaryHeaderSize + 7 + kCrcSize;
// FGM vector packet (ICD 10): headers, kind, sc, sample period (4), n (2), 12 n octets, CRC.
inline constexpr std::size_t kFgmFixedSize =
    kPrimaryHeaderSize + kSecondaryHeaderSize + 8 + kCrcSize;
inline constexpr int kMaxFgmVectorsPerPacket = 2048;

enum class PacketKind : std::uint8_t {
  kScience = 0x01,
  kSunPulse = 0x02,
  kAttitude = 0x03,
  kFgm = 0x04
};
inline constexpr std::size_t kPacketKindCount = 4;  // codes 1..4
std::string_view packetKindName(PacketKind k);

enum class Compression : std::uint8_t { kDelta12 = 0, kCoarseDelta12 = 1, kRaw16 = 2 };

// Why a packet was not used. Every rejection is counted under exactly one reason.
enum class RejectReason : std::uint8_t {
  kCrc = 0,       // packet error control does not match (ICD 7)
  kLength,        // too short, or the length field disagrees with the octets received / the kind
  kKind,          // packet kind octet unknown, or not the kind the APID is configured for
  kSpacecraft,    // spacecraft octet not 1..4, or not the spacecraft the APID is configured for
  kApid,          // APID not in the configured map
  kCountRange,    // science n outside 1..4096, FGM n outside 1..2048
  kBlockLength,   // science component blocks, FGM vectors do not fill the packet as n says
  kDecodedRange,  // a decoded count left 0..65535
  kDuplicate,     // same APID, sequence count and time as a packet already taken
  kLate,          // count and time behind the stream's position, beyond the reorder window
  kHeader,       // primary header fixed fields wrong: version, type, secondary flag, sequence flags
  kField,        // a field value outside the ICD: rate, compression, shift, attitude angles,
                 // a sun-pulse spin period or an FGM sample period of 0
  kTimeOutlier,  // ICD 8 v1.2: time did not follow on, and the packets after did not confirm it
};
inline constexpr std::size_t kRejectReasonCount = 13;
std::string_view rejectReasonName(RejectReason r);
std::optional<RejectReason> parseRejectReason(std::string_view name);

struct PrimaryHeader {
  std::uint8_t version = 0;         // bits 0-2, must be 0
  std::uint8_t type = 0;            // bit 3, 0 = telemetry
  bool secondaryHeader = true;      // bit 4, must be 1
  std::uint16_t apid = 0;           // bits 5-15
  std::uint8_t sequenceFlags = 3;   // bits 16-17, 3 = unsegmented
  std::uint16_t sequenceCount = 0;  // bits 18-31, modulo 16384
  std::uint16_t dataLength = 0;     // bits 32-47, octets in the data field minus 1

  std::size_t totalLength() const {
    return kPrimaryHeaderSize + static_cast<std::size_t>(dataLength) + 1;
  }
};

// Science packet (ICD 4) after decoding; the vectors are reused between packets.
struct SciencePacket {
  PrimaryHeader header;
  core::CucTime cuc;            // secondary header: time of the first sample
  core::Tt2000Ns t0 = 0;        // the same, in TT2000
  std::uint8_t spacecraft = 0;  // 1..4
  BitRate rate = BitRate::kNbr;
  Compression compression = Compression::kDelta12;
  std::uint8_t shift = 0;  // q for coarse deltas, else 0
  std::uint16_t n = 0;     // vector samples, 1..4096
  std::array<std::vector<std::uint16_t>, 3>
      counts;                             // TM counts per SCS component (x, y, z), n each
  std::vector<core::QualityFlags> flags;  // per vector sample: slew/saturation bits, n
};

// Sun reference pulse (ICD 5).
struct SunPulsePacket {
  PrimaryHeader header;
  core::CucTime cuc;
  core::Tt2000Ns time = 0;  // instant the Sun sensor crossed the spin-axis/Sun plane
  std::uint8_t spacecraft = 0;
  std::uint32_t spinPeriodUs = 0;  // spin period, microseconds
};

// Attitude (ICD 6): spin axis direction, valid from `time`.
struct AttitudePacket {
  PrimaryHeader header;
  core::CucTime cuc;
  core::Tt2000Ns time = 0;
  std::uint8_t spacecraft = 0;
  double raDeg = 0.0;   // right ascension, GEI J2000
  double decDeg = 0.0;  // declination, GEI J2000
};

// FGM vector packet (ICD 10): the fluxgate's calibrated field in GSE as its own ground chain
// delivers it. The components are kept as sent (binary32), so that the decode is bit-exact.
struct FgmPacket {
  PrimaryHeader header;
  core::CucTime cuc;
  core::Tt2000Ns time = 0;  // the first vector's time
  std::uint8_t spacecraft = 0;
  std::uint32_t periodUs = 0;           // microseconds between vectors, > 0
  std::uint16_t n = 0;                  // vectors, 1..2048
  std::vector<std::array<float, 3>> b;  // per vector Bx, By, Bz in GSE, nT; n of them
  // Vectors with a component that is not finite: NaN marks a vector FGM flagged invalid (ICD 10);
  // an infinity, which the ICD does not define, is taken the same way. Such a vector is not used.
  std::uint16_t invalidVectors = 0;

  // Time of vector k: the first vector's time plus k sample periods.
  core::Tt2000Ns vectorTime(int k) const {
    return time + static_cast<core::Tt2000Ns>(k) * periodUs * 1000;
  }
  static bool valid(const std::array<float, 3>& v);
};

// Big-endian field access (ICD: all multi-octet fields are big-endian).
inline std::uint16_t readBe16(const std::uint8_t* p) {
  return static_cast<std::uint16_t>((p[0] << 8) | p[1]);
}
inline std::uint32_t readBe32(const std::uint8_t* p) {
  return (static_cast<std::uint32_t>(p[0]) << 24) | (static_cast<std::uint32_t>(p[1]) << 16) |
         (static_cast<std::uint32_t>(p[2]) << 8) | p[3];
}

// TM counts to volts (ICD 4, paper Sect. 6.3.2): v = count * 10 / 65535 - 5.
inline double countsToVolts(std::uint16_t count) {
  return static_cast<double>(count) * 10.0 / 65535.0 - 5.0;
}

// Octets of one component block for n samples in a compression mode (ICD 4).
inline std::size_t blockSize(Compression c, int n) {
  if (c == Compression::kRaw16) return 2 * static_cast<std::size_t>(n);
  return 2 + (3 * static_cast<std::size_t>(n - 1) + 1) / 2;
}

}  // namespace staff::telemetry
