// Packet streams with an exactly known field, for pipeline tests: a field given in SR2 as complex
// exponentials, rotated into the spinning sensor frame by the true geometry, and passed through the
// analytic instrument model as a continuous-time filter (each exponential multiplied by alpha at
// its own frequency), then ADC counts, the on-board encoder, CCSDS packets, sun pulses, attitude.
#pragma once

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <complex>
#include <numbers>
#include <vector>

#include "calibration/InstrumentModel.hpp"
#include "frames/FrameChain.hpp"
#include "telemetry/PacketEncoder.hpp"

namespace staff::pipeline::testing {

using cd = std::complex<double>;

// B_SR2(t) += Re(amplitude e^{2 pi i f t}), t in seconds from the stream start.
struct FieldTone {
  Eigen::Vector3cd amplitudeSr2;
  double frequencyHz = 0.0;
};

struct StreamSegment {
  core::BitRate rate = core::BitRate::kNbr;
  double durationS = 120.0;
  double gapBeforeS = 0.0;  // time with no packets before this segment (sequence counts jump too)
  telemetry::Compression compression = telemetry::Compression::kDelta12;  // ICD 4
  std::uint8_t shift = 0;                                                 // q of kCoarseDelta12
  bool newSegment = true;  // false: same rate, counts and time follow on (a compression change)
};

struct StreamSpec {
  int spacecraft = 1;
  core::Tt2000Ns t0 = 536500869184000000;  // 2017-01-01T00:00:00 UTC
  double spinPeriodS = 4.0;
  double firstPulseS = 0.37;  // first sun pulse after t0
  std::vector<StreamSegment> segments{StreamSegment{}};
  int packetSeconds = 1;
  std::vector<FieldTone> tones;
  bool sendAttitude = true;
  double attitudeAtS = 0.0;             // valid-from time of the attitude packet
  double raDeg = 270.0, decDeg = 66.0;  // spin axis, GEI J2000
  std::vector<int> dropScience;         // science packet numbers (0-based) not sent
  std::vector<int> dropPulses;          // sun pulse numbers (0-based) not sent
  double pulseDelayS = 0.0;             // sun-pulse packets sent this long after the pulse
  double attitudeDelayS = 0.0;          // the attitude packet sent this long after its time
};

struct StreamOut {
  std::vector<std::vector<std::uint8_t>> packets;  // in emission order
  std::uint64_t sciencePackets = 0;
  std::uint64_t samples = 0;  // samples in the packets sent
  std::uint64_t droppedSamples = 0;
};

// Counts of a voltage (ICD 4 inverse), clipped to the ADC range.
inline std::uint16_t voltsToCounts(double v) {
  const double c = std::round((v + 5.0) * 65535.0 / 10.0);
  return static_cast<std::uint16_t>(std::clamp(c, 0.0, 65535.0));
}

inline StreamOut makeStream(const StreamSpec& s, const frames::FrameChain& chain) {
  struct Timed {
    double emitS;
    std::vector<std::uint8_t> bytes;
  };
  std::vector<Timed> out;
  const std::uint16_t sciApid = static_cast<std::uint16_t>(0x100 * s.spacecraft + 1);
  const std::uint16_t sunApid = static_cast<std::uint16_t>(0x100 * s.spacecraft + 2);
  const std::uint16_t attApid = static_cast<std::uint16_t>(0x100 * s.spacecraft + 3);
  const auto sc = static_cast<std::uint8_t>(s.spacecraft);
  // SCS = K Rz(-phi) SR2 with K = (DSS_to_SRS SCS_to_DSS)^-1, Rz(-phi) = Z0 + e^{i phi} Zp + e^{-i
  // phi} Zm.
  const Eigen::Matrix3d k = (chain.dssToSrs().matrix() * chain.scsToDss().matrix()).inverse();
  Eigen::Matrix3cd z0 = Eigen::Matrix3cd::Zero(), zp = Eigen::Matrix3cd::Zero();
  z0(2, 2) = 1.0;
  zp(0, 0) = 0.5;
  zp(0, 1) = cd(0, -0.5);
  zp(1, 0) = cd(0, 0.5);
  zp(1, 1) = 0.5;
  const Eigen::Matrix3cd zm = zp.conjugate();
  const double ws = 2 * std::numbers::pi / s.spinPeriodS;
  const double phic = chain.phi0Rad() - ws * s.firstPulseS;  // phi(t) = ws t + phic
  struct Term {
    Eigen::Vector3cd v;  // SCS complex amplitude
    double f;            // signed frequency, Hz
  };
  std::vector<Term> terms;
  for (const FieldTone& t : s.tones) {
    terms.push_back({k.cast<cd>() * (z0 * t.amplitudeSr2), t.frequencyHz});
    terms.push_back({k.cast<cd>() * (zp * t.amplitudeSr2) * std::polar(1.0, phic),
                     t.frequencyHz + 1.0 / s.spinPeriodS});
    terms.push_back({k.cast<cd>() * (zm * t.amplitudeSr2) * std::polar(1.0, -phic),
                     t.frequencyHz - 1.0 / s.spinPeriodS});
  }
  StreamOut result;
  std::uint16_t seq = 0, sunSeq = 0;
  int packetNo = 0;
  double segStart = 0.0;
  double end = 0.0;
  for (const StreamSegment& seg : s.segments) {
    segStart = end + seg.gapBeforeS;
    if (!seg.newSegment) segStart = end;
    if (seg.gapBeforeS > 0) seq = static_cast<std::uint16_t>(seq + 3);  // lost packets in the gap
    const auto fs = core::sampleRateHz(seg.rate);
    std::array<calibration::InstrumentModelParams, 3> model;
    for (int c = 0; c < 3; ++c)
      model[c] = calibration::InstrumentModelParams::unit(seg.rate, s.spacecraft, c);
    std::vector<std::array<cd, 3>> alpha(terms.size());
    for (std::size_t i = 0; i < terms.size(); ++i)
      for (int c = 0; c < 3; ++c)
        alpha[i][c] = calibration::instrumentResponse(model[c], terms[i].f);
    const int n = static_cast<int>(fs) * s.packetSeconds;
    const int packets = static_cast<int>(std::round(seg.durationS / s.packetSeconds));
    for (int p = 0; p < packets; ++p, ++packetNo) {
      const core::Tt2000Ns pt0 =
          s.t0 + static_cast<std::int64_t>(std::llround((segStart + p * s.packetSeconds) * 1e9));
      const core::SampleClock clock(pt0, fs);
      std::array<std::vector<std::uint16_t>, 3> counts;
      for (int j = 0; j < n; ++j) {
        const double t = clock.secondsFrom(s.t0, j);
        for (int c = 0; c < 3; ++c) {
          double v = 0.0;
          for (std::size_t i = 0; i < terms.size(); ++i)
            v += (alpha[i][c] * terms[i].v(c) *
                  std::polar(1.0, 2 * std::numbers::pi * terms[i].f * t))
                     .real();
          counts[c].push_back(voltsToCounts(v));
        }
      }
      telemetry::ScienceHeader h;
      h.apid = sciApid;
      h.sequenceCount = seq++;
      h.t0 = pt0;
      h.spacecraft = sc;
      h.rate = seg.rate;
      h.compression = seg.compression;
      h.shift = seg.shift;
      const bool drop =
          std::find(s.dropScience.begin(), s.dropScience.end(), packetNo) != s.dropScience.end();
      if (drop) {
        result.droppedSamples += static_cast<std::uint64_t>(n);
        continue;
      }
      out.push_back({segStart + (p + 1) * s.packetSeconds,
                     telemetry::encodeSciencePacket(h, {counts[0], counts[1], counts[2]})});
      ++result.sciencePackets;
      result.samples += static_cast<std::uint64_t>(n);
    }
    end = segStart + packets * s.packetSeconds;
  }
  int pulseNo = 0;
  for (double tp = s.firstPulseS; tp < end; tp += s.spinPeriodS, ++pulseNo) {
    if (std::find(s.dropPulses.begin(), s.dropPulses.end(), pulseNo) != s.dropPulses.end())
      continue;
    const core::Tt2000Ns t = s.t0 + static_cast<std::int64_t>(std::llround(tp * 1e9));
    out.push_back(
        {tp + s.pulseDelayS, telemetry::encodeSunPulsePacket(
                                 sunApid, sunSeq++, t, sc,
                                 static_cast<std::uint32_t>(std::llround(s.spinPeriodS * 1e6)))});
  }
  if (s.sendAttitude) {
    const core::Tt2000Ns t = s.t0 + static_cast<std::int64_t>(std::llround(s.attitudeAtS * 1e9));
    out.push_back({s.attitudeAtS - 1e-6 + s.attitudeDelayS,
                   telemetry::encodeAttitudePacket(attApid, 0, t, sc, s.raDeg, s.decDeg)});
  }
  std::stable_sort(out.begin(), out.end(),
                   [](const Timed& a, const Timed& b) { return a.emitS < b.emitS; });
  for (auto& t : out) result.packets.push_back(std::move(t.bytes));
  return result;
}

}  // namespace staff::pipeline::testing
