// Science, sun-pulse, attitude and FGM packets of the simulated stream.
#include "simulation/PacketAssembler.hpp"

#include <algorithm>
#include <cmath>

#include "core/Error.hpp"
#include "telemetry/PacketEncoder.hpp"

namespace staff::simulation {

using telemetry::PacketKind;

std::uint16_t adcCounts(double volts, bool& clipped) {
  const double c = std::round((volts + 5.0) * 65535.0 / 10.0);
  clipped = !(c > 0.0 && c < 65535.0);
  return static_cast<std::uint16_t>(std::clamp(std::isnan(c) ? 0.0 : c, 0.0, 65535.0));
}

PacketAssembler::PacketAssembler(const TelemetrySpec& spec, int spacecraft,
                                 const telemetry::ApidMap& apids, std::uint64_t seed)
    : spec_(spec),
      spacecraft_(static_cast<std::uint8_t>(spacecraft)),
      apids_(apids),
      loss_(seed, "packet_loss") {
  for (PacketKind k : {PacketKind::kScience, PacketKind::kSunPulse, PacketKind::kAttitude})
    if (!apids_.apidFor(spacecraft_, k))
      throw core::ConfigError(
          "apids",
          "no APID for spacecraft " + std::to_string(spacecraft) + " " +
              std::string(telemetry::packetKindName(k)) + " packets",
          "map every packet kind of the simulated spacecraft in the daemon configuration");
}

std::uint16_t PacketAssembler::apid(PacketKind kind) const {
  return *apids_.apidFor(spacecraft_, kind);
}

void PacketAssembler::beginSegment(core::BitRate rate, const core::SampleClock& clock) {
  STAFF_ASSERT(counts_[0].empty(), "the previous segment was ended");
  rate_ = rate;
  clock_ = clock;
  nextIndex_ = 0;
  perPacket_ = spec_.samplesPerPacketAt(rate);
  for (auto& c : counts_) c.reserve(static_cast<std::size_t>(perPacket_));
}

bool PacketAssembler::add(const std::array<std::uint16_t, 3>& counts, std::vector<SimPacket>& out) {
  for (int c = 0; c < 3; ++c) counts_[c].push_back(counts[c]);
  ++nextIndex_;
  if (static_cast<int>(counts_[0].size()) < perPacket_) return false;
  return emit(out);
}

bool PacketAssembler::endSegment(std::vector<SimPacket>& out) {
  return counts_[0].empty() ? false : emit(out);
}

bool PacketAssembler::emit(std::vector<SimPacket>& out) {
  const auto n = static_cast<std::int64_t>(counts_[0].size());
  const std::int64_t first = nextIndex_ - n;
  telemetry::ScienceHeader h;
  h.apid = apid(PacketKind::kScience);
  h.sequenceCount = sequence_[0];
  sequence_[0] = static_cast<std::uint16_t>((sequence_[0] + 1) % telemetry::kSequenceModulus);
  h.t0 = clock_.timeNs(first);
  h.spacecraft = spacecraft_;
  h.rate = rate_;
  h.compression = spec_.compression;
  h.shift = spec_.compression == telemetry::Compression::kCoarseDelta12
                ? static_cast<std::uint8_t>(spec_.coarseShift)
                : 0;
  std::array<telemetry::ComponentReconstruction, 3> rec;
  SimPacket p;
  p.kind = PacketKind::kScience;
  p.emitTime = clock_.timeNs(nextIndex_ - 1);
  p.bytes = telemetry::encodeSciencePacket(h, {counts_[0], counts_[1], counts_[2]}, &rec);
  p.lost = loss_.bernoulli(spec_.packetLossProbability);
  lastLost_ = p.lost;
  // The decoder's flags (ICD 4): a delta at a limit, a decoded count at a rail.
  static constexpr std::array<core::QualityFlags, 3> kSlew{core::kSlewLimitedX, core::kSlewLimitedY,
                                                           core::kSlewLimitedZ};
  static constexpr std::array<core::QualityFlags, 3> kSat{
      core::kAdcSaturatedX, core::kAdcSaturatedY, core::kAdcSaturatedZ};
  flags_.assign(static_cast<std::size_t>(n), 0);
  for (std::size_t k = 0; k < flags_.size(); ++k) {
    for (int c = 0; c < 3; ++c) {
      if (rec[c].slewLimited[k]) flags_[k] |= kSlew[c] | core::kSlewLimited;
      const std::uint16_t r = rec[c].counts[k];
      if (r == 0 || r == 65535) flags_[k] |= kSat[c] | core::kAdcSaturated;
    }
  }
  out.push_back(std::move(p));
  for (auto& c : counts_) c.clear();
  return true;
}

SimPacket PacketAssembler::sunPulse(core::Tt2000Ns time, std::uint32_t periodUs, bool dropped) {
  SimPacket p;
  p.kind = PacketKind::kSunPulse;
  p.emitTime = time;
  p.lost = dropped;
  // A dropped pulse was never made on board: it takes no sequence count.
  p.bytes = telemetry::encodeSunPulsePacket(apid(PacketKind::kSunPulse), sequence_[1], time,
                                            spacecraft_, periodUs);
  if (!dropped)
    sequence_[1] = static_cast<std::uint16_t>((sequence_[1] + 1) % telemetry::kSequenceModulus);
  return p;
}

SimPacket PacketAssembler::attitude(core::Tt2000Ns validFrom, double raDeg, double decDeg) {
  SimPacket p;
  p.kind = PacketKind::kAttitude;
  p.emitTime = validFrom;
  p.bytes = telemetry::encodeAttitudePacket(apid(PacketKind::kAttitude), sequence_[2], validFrom,
                                            spacecraft_, raDeg, decDeg);
  sequence_[2] = static_cast<std::uint16_t>((sequence_[2] + 1) % telemetry::kSequenceModulus);
  p.lost = loss_.bernoulli(spec_.packetLossProbability);
  return p;
}

SimPacket PacketAssembler::fgm(core::Tt2000Ns firstVector, std::uint32_t periodUs,
                               std::span<const std::array<float, 3>> b) {
  const auto a = apids_.apidFor(spacecraft_, PacketKind::kFgm);
  if (!a)
    throw core::ConfigError(
        "apids", "no APID for spacecraft " + std::to_string(spacecraft_) + " fgm packets",
        "map the FGM kind (ICD 10) of the simulated spacecraft in the daemon configuration");
  SimPacket p;
  p.kind = PacketKind::kFgm;
  p.emitTime = firstVector + static_cast<core::Tt2000Ns>(b.size() - 1) * periodUs * 1000;
  p.bytes = telemetry::encodeFgmPacket(*a, sequence_[3], firstVector, spacecraft_, periodUs, b);
  sequence_[3] = static_cast<std::uint16_t>((sequence_[3] + 1) % telemetry::kSequenceModulus);
  return p;
}

}  // namespace staff::simulation
