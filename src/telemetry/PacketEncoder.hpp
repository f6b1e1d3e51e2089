// Packet encoder: the on-board semantics of ICD 4 (delta rounding, clamping, reconstruction
// tracking) and packet assembly for all four kinds. Used by the simulator and the tests.
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <vector>

#include "telemetry/Packets.hpp"

namespace staff::telemetry {

// What the on-board encoder transmitted for one component: the counts a decoder will reconstruct
// and, per sample, whether the delta sat at a limit (-2048 or +2047: slew-limited, ICD 4).
struct ComponentReconstruction {
  std::vector<std::uint16_t> counts;  // r[k], what the ground decodes
  std::vector<bool> slewLimited;      // delta at -2048 or +2047
};

// Fields of a science packet other than the samples.
struct ScienceHeader {
  std::uint16_t apid = 0;
  std::uint16_t sequenceCount = 0;  // taken modulo 16384
  core::Tt2000Ns t0 = 0;  // first sample time, rounded to the nearest CUC tick on the wire
  std::uint8_t spacecraft = 1;
  BitRate rate = BitRate::kNbr;
  Compression compression = Compression::kDelta12;
  std::uint8_t shift = 0;  // q for kCoarseDelta12 (1..4), else ignored and sent as 0
};

// On-board delta encoding of one component (ICD 4):
//   r[0] = x[0]; d[k] = clamp(round((x[k] - r[k-1]) / 2^q), -2048, 2047); r[k] = r[k-1] + d[k] 2^q.
// round() is to nearest, ties away from zero. Where a coarse delta would take r outside 0..65535
// (possible only with q > 0, by rounding up near a rail) the delta is moved one unit towards the
// range, so that the encoder never emits a packet the ICD calls corrupt. Appends the block octets.
void encodeDeltaBlock(std::span<const std::uint16_t> x, int q, std::vector<std::uint8_t>& out,
                      ComponentReconstruction* rec);

// Builds a science packet from ADC counts per SCS component (equal lengths, 1..4096 samples).
// `rec`, if given, receives what the ground will decode, per component.
std::vector<std::uint8_t> encodeSciencePacket(
    const ScienceHeader& h, const std::array<std::span<const std::uint16_t>, 3>& x,
    std::array<ComponentReconstruction, 3>* rec = nullptr);

std::vector<std::uint8_t> encodeSunPulsePacket(std::uint16_t apid, std::uint16_t sequenceCount,
                                               core::Tt2000Ns time, std::uint8_t spacecraft,
                                               std::uint32_t spinPeriodUs);

std::vector<std::uint8_t> encodeAttitudePacket(std::uint16_t apid, std::uint16_t sequenceCount,
                                               core::Tt2000Ns validFrom, std::uint8_t spacecraft,
                                               double raDeg, double decDeg);

// FGM vector packet (ICD 10): 1..2048 vectors (GSE, nT), `periodUs` > 0 between them, the first
// at `firstVector` (rounded to the nearest CUC tick on the wire). Throws std::invalid_argument
// outside those ranges.
std::vector<std::uint8_t> encodeFgmPacket(std::uint16_t apid, std::uint16_t sequenceCount,
                                          core::Tt2000Ns firstVector, std::uint8_t spacecraft,
                                          std::uint32_t periodUs,
                                          std::span<const std::array<float, 3>> b);

// Writes the primary header, the secondary header (CUC of `time`) into `out` (reserved by the
// caller) and, once the body is appended, `finishPacket` fills in the length and the CRC.
void beginPacket(std::vector<std::uint8_t>& out, std::uint16_t apid, std::uint16_t sequenceCount,
                 core::Tt2000Ns time);
void finishPacket(std::vector<std::uint8_t>& out);

}  // namespace staff::telemetry
