// What the simulator produces: packets in emission order, the truth per sample, counters.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <vector>

#include "core/BitRate.hpp"
#include "core/QualityFlags.hpp"
#include "core/Time.hpp"
#include "core/Vec3.hpp"
#include "telemetry/Packets.hpp"

namespace staff::simulation {

struct SimPacket {
  core::Tt2000Ns emitTime = 0;  // when it leaves the spacecraft: a science packet when its last
                                // sample is taken, a sun pulse at the pulse, an attitude at its
                                // valid-from time, an FGM packet when its last vector is taken
  telemetry::PacketKind kind = telemetry::PacketKind::kScience;
  bool lost = false;  // not delivered: lost in transit (the sequence count was used), or a sun
                      // pulse that was dropped on board (no packet; the spin turned all the same)
  std::vector<std::uint8_t> bytes;  // the CCSDS packet (ICD 2-7), also for lost ones
};

// The truth at one sample instant (docs/simulation.md, "What the truth is").
//   bGse, bSr2: the total field at the sample time (DC + waves + turbulence), GSE and SR2.
//   dcGse, dcSr2: the DC field model B0(t) alone (level, rotation, reversal), all three components.
//   Without DC: b - dc. The spin-plane DC field that the calibration estimates is (dcSr2.x,
//   dcSr2.y): B_perp = hypot of those, phase atan2(y, x), at the sample instant.
struct TruthSample {
  core::Tt2000Ns time = 0;  // sample time (exact clock, rounded to the ns)
  core::BitRate rate = core::BitRate::kNbr;
  std::uint32_t segment = 0;  // rate segment, 1-based
  core::Vec3<core::frame::Gse> bGse, dcGse;
  core::Vec3<core::frame::Sr2> bSr2, dcSr2;
  double spinPhaseRad = 0.0;              // the rotation's phi (ICD 9) at the sample
  std::array<double, 3> voltsScs{};       // analogue output per SCS axis, before the ADC
  std::array<std::uint16_t, 3> counts{};  // ADC counts (clipped to 0..65535)
  core::QualityFlags clipped =
      0;                         // kAdcSaturatedX/Y/Z: the analogue value was outside the ADC range
  core::QualityFlags flags = 0;  // what the ground decoder flags (ICD 4): slew-limited and
                                 // saturated, per component and summary bits
  bool sent = true;              // its packet was delivered

  double bPerpNt() const { return std::hypot(dcSr2.x(), dcSr2.y()); }
  double dcPhaseRad() const { return std::atan2(dcSr2.y(), dcSr2.x()); }
};

struct SimBatch {
  std::vector<SimPacket> packets;  // emission order
  std::vector<TruthSample> truth;  // sample order
  void clear() {
    packets.clear();
    truth.clear();
  }
};

struct SimCounters {
  std::uint64_t samples = 0;         // samples taken
  std::uint64_t samplesLost = 0;     // in science packets lost in transit
  std::uint64_t sciencePackets = 0;  // produced (delivered + lost)
  std::uint64_t sciencePacketsLost = 0;
  std::uint64_t sunPulses = 0;         // crossings within the scenario
  std::uint64_t sunPulsesDropped = 0;  // of those, no packet
  std::uint64_t attitudePackets = 0;   // produced (delivered + lost)
  std::uint64_t attitudePacketsLost = 0;
  std::uint64_t fgmPackets = 0;  // FGM vector packets (ICD 10), never lost
  std::uint64_t fgmVectors = 0;
  std::uint64_t clippedSamples = 0;      // a component outside the ADC range
  std::uint64_t slewLimitedSamples = 0;  // a component's delta at a limit
  std::uint64_t segments = 0;            // rate segments begun
  std::uint64_t blocks = 0;              // forward-model blocks computed
};

}  // namespace staff::simulation
