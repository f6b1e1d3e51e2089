// PacketAssembler: ADC counts into science packets through the on-board delta encoder, and the
// sun-pulse, attitude and FGM packets, with per-APID sequence counts and losses in transit.
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <vector>

#include "simulation/RandomStream.hpp"
#include "simulation/ScenarioSpec.hpp"
#include "simulation/SimTypes.hpp"

namespace staff::simulation {

// The ADC of ICD 4 inverted: count = round((v + 5) 65535 / 10), clipped to 0..65535. `clipped`
// reports whether the unclipped value reached a rail.
std::uint16_t adcCounts(double volts, bool& clipped);

// Collects the samples of one rate segment and cuts them into packets of samplesPerPacket (the
// last of a segment shorter), encoded by telemetry::encodeSciencePacket (the on-board delta
// semantics of ICD 4). The decoder's flags for each sample follow from the encoder's
// reconstruction. A packet is lost with packetLossProbability; its sequence count is used all the
// same (ICD 2: counts per APID modulo 16384), so the ground sees the jump.
//
// Stores the counts of the packet being filled (at most 4096 samples), the sequence counts per
// kind and the loss random stream. Not thread-safe.
class PacketAssembler {
 public:
  PacketAssembler(const TelemetrySpec& spec, int spacecraft, const telemetry::ApidMap& apids,
                  std::uint64_t seed);

  // Starts a segment: samples at clock, from index 0.
  void beginSegment(core::BitRate rate, const core::SampleClock& clock);
  // One sample. When it completes a packet, appends the packet to `out` and returns true, with
  // the per-sample decoder flags in packetFlags() and the packet's fate in lastLost().
  bool add(const std::array<std::uint16_t, 3>& counts, std::vector<SimPacket>& out);
  // Ends the segment: a partial packet, if any (same return as add()).
  bool endSegment(std::vector<SimPacket>& out);

  const std::vector<core::QualityFlags>& packetFlags() const { return flags_; }
  bool lastLost() const { return lastLost_; }
  std::size_t pendingSamples() const { return counts_[0].size(); }

  SimPacket sunPulse(core::Tt2000Ns time, std::uint32_t periodUs, bool dropped);
  SimPacket attitude(core::Tt2000Ns validFrom, double raDeg, double decDeg);
  // An FGM vector packet (ICD 10), emitted at its last vector's time; never lost. Throws
  // core::ConfigError when the APID map has no FGM APID for the spacecraft.
  SimPacket fgm(core::Tt2000Ns firstVector, std::uint32_t periodUs,
                std::span<const std::array<float, 3>> b);

 private:
  bool emit(std::vector<SimPacket>& out);
  std::uint16_t apid(telemetry::PacketKind kind) const;

  TelemetrySpec spec_;  // compression, shift, packet size, loss
  std::uint8_t spacecraft_ = 1;
  telemetry::ApidMap apids_;                 // APID per kind for this spacecraft
  RandomStream loss_;                        // packet losses in transit
  std::array<std::uint16_t, 4> sequence_{};  // next count per kind (science, sun, attitude, FGM)
  core::BitRate rate_ = core::BitRate::kNbr;
  core::SampleClock clock_;                           // the segment's sample clock
  std::int64_t nextIndex_ = 0;                        // segment index of the next sample
  int perPacket_ = 25;                                // samples per packet at this rate
  std::array<std::vector<std::uint16_t>, 3> counts_;  // the packet being filled
  std::vector<core::QualityFlags> flags_;             // decoder flags of the last packet
  bool lastLost_ = false;
};

}  // namespace staff::simulation
