// A simulated spacecraft-1 stream for the reliability tests and a fault injector with exact
// bookkeeping: what was corrupted, lost, duplicated, re-ordered, cut and padded with garbage, and
// from that, per ICD 1 and 8 and the documented reader/tracker rules, what staffd must report.
//
// Stream: NBR, then HBR, then NBR again (two mode switches), one science packet per second, sun
// pulses at a 4.0 s spin that changes to 4.3 s, runs of missing sun pulses, no attitude for the
// first seconds and then two attitude packets (an attitude change), a few slew-limited and
// ADC-saturated samples. All timing comes from the packets; nothing depends on wall-clock time.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <map>
#include <numbers>
#include <random>
#include <set>
#include <string>
#include <vector>

#include "core/BitRate.hpp"
#include "core/QualityFlags.hpp"
#include "core/Time.hpp"
#include "telemetry/PacketEncoder.hpp"
#include "telemetry/Packets.hpp"

namespace staff::reliability {

enum class PacketType { kScience, kSunPulse, kAttitude };

struct StreamPacket {
  PacketType type = PacketType::kScience;
  std::vector<std::uint8_t> bytes;
  double emitS = 0.0;  // emission order key (seconds from the stream start)
  int science = -1;    // science packets: index in the science stream (= sequence count)
  int n = 0;           // science: samples
  core::BitRate rate = core::BitRate::kNbr;
  std::vector<core::QualityFlags>
      badInput;  // science: slew/saturation flags the ICD implies, per sample
};

struct StreamPlan {
  core::Tt2000Ns t0 = 536500869184000000;  // 2017-01-01T00:00:00 UTC
  struct Segment {
    core::BitRate rate;
    int packets;  // one per second
  };
  std::vector<Segment> segments{
      {core::BitRate::kNbr, 900}, {core::BitRate::kHbr, 100}, {core::BitRate::kNbr, 700}};
  double firstPulseS = 0.37;
  double spinPeriodS = 4.0;
  double spinPeriodChangeAtS = 800.0;  // pulses from here on come every newSpinPeriodS
  double newSpinPeriodS = 4.3;
  std::vector<std::pair<double, int>> missingPulses{{400.0, 3}, {1200.0, 2}};  // (from, how many)
  std::vector<std::array<double, 3>> attitudes{{50.0, 270.0, 66.0},
                                               {1300.0, 268.0, 64.0}};  // (valid from, RA, Dec)
  std::set<int> slewPackets{100, 950,
                            1500};      // science packets with a step the encoder cannot follow
  std::set<int> saturatedPackets{300};  // science packets driven into the ADC rail
};

inline std::vector<StreamPacket> makeCleanStream(const StreamPlan& plan) {
  std::vector<StreamPacket> out;
  int sci = 0;
  double segStart = 0.0;
  for (const auto& seg : plan.segments) {
    const int fs = static_cast<int>(core::sampleRateHz(seg.rate));
    for (int p = 0; p < seg.packets; ++p, ++sci) {
      const double ts = segStart + p;
      const core::Tt2000Ns pt0 = plan.t0 + static_cast<std::int64_t>(std::llround(ts * 1e9));
      std::array<std::vector<std::uint16_t>, 3> counts;
      for (int j = 0; j < fs; ++j) {
        const double t = ts + static_cast<double>(j) / fs;
        for (int c = 0; c < 3; ++c) {
          double v = 32768 + 2000 * std::sin(2 * std::numbers::pi * 0.25 * t + c) +
                     300 * std::sin(2 * std::numbers::pi * 3.0 * t + 2 * c);
          if (plan.slewPackets.count(sci) && c == 0 && j >= fs / 5) v += 9000;
          if (plan.saturatedPackets.count(sci) && c == 1 && j >= 2) v = 65535;
          counts[c].push_back(static_cast<std::uint16_t>(std::clamp(std::round(v), 0.0, 65535.0)));
        }
      }
      telemetry::ScienceHeader h;
      h.apid = 0x101;
      h.sequenceCount = static_cast<std::uint16_t>(sci % telemetry::kSequenceModulus);
      h.t0 = pt0;
      h.spacecraft = 1;
      h.rate = seg.rate;
      h.compression =
          sci % 7 == 3 ? telemetry::Compression::kRaw16 : telemetry::Compression::kDelta12;
      std::array<telemetry::ComponentReconstruction, 3> rec;
      StreamPacket sp;
      sp.bytes = telemetry::encodeSciencePacket(h, {counts[0], counts[1], counts[2]}, &rec);
      sp.type = PacketType::kScience;
      sp.emitS = ts + 1.0;  // sent when its last sample has been taken
      sp.science = sci;
      sp.n = fs;
      sp.rate = seg.rate;
      // ICD 4: a delta at a limit is slew-limited; count 0 or 65535 is ADC saturation.
      static constexpr core::QualityFlags kSlew[3] = {core::kSlewLimitedX, core::kSlewLimitedY,
                                                      core::kSlewLimitedZ};
      static constexpr core::QualityFlags kSat[3] = {core::kAdcSaturatedX, core::kAdcSaturatedY,
                                                     core::kAdcSaturatedZ};
      sp.badInput.assign(static_cast<std::size_t>(fs), 0);
      for (int j = 0; j < fs; ++j) {
        for (int c = 0; c < 3; ++c) {
          const bool uncompressed = h.compression == telemetry::Compression::kRaw16;
          if (!uncompressed && rec[c].slewLimited[j])
            sp.badInput[j] |= core::kSlewLimited | kSlew[c];
          const std::uint16_t r = uncompressed ? counts[c][j] : rec[c].counts[j];
          if (r == 0 || r == 65535) sp.badInput[j] |= core::kAdcSaturated | kSat[c];
        }
      }
      out.push_back(std::move(sp));
    }
    segStart += seg.packets;
  }
  const double end = segStart;
  std::uint16_t sunSeq = 0;
  double tp = plan.firstPulseS;
  while (tp < end) {
    const double period = tp < plan.spinPeriodChangeAtS ? plan.spinPeriodS : plan.newSpinPeriodS;
    bool missing = false;
    for (const auto& [from, count] : plan.missingPulses) {
      // the first `count` pulses at or after `from`
      if (tp >= from && tp < from + count * period - 1e-9) missing = true;
    }
    if (!missing) {
      StreamPacket sp;
      sp.type = PacketType::kSunPulse;
      const core::Tt2000Ns t = plan.t0 + static_cast<std::int64_t>(std::llround(tp * 1e9));
      sp.bytes = telemetry::encodeSunPulsePacket(
          0x102, sunSeq, t, 1, static_cast<std::uint32_t>(std::llround(period * 1e6)));
      sp.emitS = tp;
      out.push_back(std::move(sp));
    }
    ++sunSeq;  // a pulse not sent still uses its count
    tp += period;
  }
  std::uint16_t attSeq = 0;
  for (const auto& [from, ra, dec] : plan.attitudes) {
    StreamPacket sp;
    sp.type = PacketType::kAttitude;
    const core::Tt2000Ns t = plan.t0 + static_cast<std::int64_t>(std::llround(from * 1e9));
    sp.bytes = telemetry::encodeAttitudePacket(0x103, attSeq++, t, 1, ra, dec);
    sp.emitS = from - 1e-6;
    out.push_back(std::move(sp));
  }
  std::stable_sort(out.begin(), out.end(),
                   [](const StreamPacket& a, const StreamPacket& b) { return a.emitS < b.emitS; });
  return out;
}

enum class Fault { kNone, kCrc, kLost, kDuplicate, kReorderFirst, kReorderSecond, kTruncated };

struct FaultRates {
  double crc = 0.01, lost = 0.005, duplicate = 0.005, reorder = 0.002;  // of all packets
  int truncated = 6;     // packets cut short (followed by the next packet)
  int garbageRuns = 20;  // runs of 1..40 garbage octets between packets
};

// What was done to the clean stream, packet by packet, and the wire images of it.
struct FaultedStream {
  std::vector<StreamPacket> clean;  // emission order
  std::vector<Fault> fault;         // per clean packet
  std::vector<int> truncatedTo;     // per clean packet: octets kept when kTruncated
  std::vector<std::vector<std::uint8_t>> garbageAfter;  // per clean packet: octets written after it
  std::vector<std::vector<std::uint8_t>> messages;      // live: one ZeroMQ message per element
  std::vector<std::uint8_t> file;                       // replay: the raw packet file
  std::map<Fault, int> injected;
  std::uint64_t garbageOctets = 0, truncatedOctets = 0;
  int garbageMessagesShort = 0;  // live: garbage messages shorter than a primary header
};

inline FaultedStream injectFaults(std::vector<StreamPacket> clean, const FaultRates& rates,
                                  std::uint64_t seed) {
  FaultedStream f;
  const std::size_t m = clean.size();
  f.fault.assign(m, Fault::kNone);
  f.truncatedTo.assign(m, 0);
  f.garbageAfter.assign(m, {});
  std::mt19937_64 rng(seed);
  // Packets that carry the scenario get no fault: attitude, the packets around a mode switch (so
  // every gap is within one rate), the first and last few, the flagged-sample packets.
  std::vector<bool> busy(m, false);  // a fault at or next to it already
  std::vector<int> sciencePos;       // emission position of each science packet
  for (std::size_t i = 0; i < m; ++i)
    if (clean[i].type == PacketType::kScience) sciencePos.push_back(static_cast<int>(i));
  auto protect = [&](std::size_t i) { busy[i] = true; };
  for (std::size_t i = 0; i < m; ++i) {
    const StreamPacket& p = clean[i];
    if (p.type == PacketType::kAttitude || i < 6 || i + 12 >= m) protect(i);
    if (p.type == PacketType::kScience) {
      const int s = p.science;
      const auto rateAt = [&](int k) {
        return clean[static_cast<std::size_t>(sciencePos[static_cast<std::size_t>(k)])].rate;
      };
      for (int d = -3; d <= 3; ++d) {
        const int k = s + d;
        if (k > 0 && k < static_cast<int>(sciencePos.size()) && rateAt(k) != rateAt(k - 1))
          protect(i);
      }
      for (const auto& b : p.badInput)
        if (b) protect(i);
    }
  }
  // A fault needs two clean packets on each side: then every damaged packet is followed by a good
  // one, which is what lets the reader tell it from garbage (RawFileReader: "confirmed").
  auto freeAround = [&](std::size_t i, std::size_t j) {
    if (i < 2 || j + 2 >= m) return false;
    for (std::size_t k = i - 2; k <= j + 2; ++k)
      if (busy[k]) return false;
    return true;
  };
  auto take = [&](std::size_t i, std::size_t j) {
    for (std::size_t k = i - 2; k <= j + 2; ++k) busy[k] = true;
  };
  auto pick = [&](auto&& eligible) -> std::size_t {
    for (int tries = 0; tries < 100000; ++tries) {
      const std::size_t i = std::uniform_int_distribution<std::size_t>(0, m - 1)(rng);
      if (eligible(i)) return i;
    }
    ADD_FAILURE() << "no place left for a fault";
    return m;
  };
  const auto count = [&](double rate) {
    return static_cast<int>(std::lround(rate * static_cast<double>(m)));
  };
  for (int k = 0; k < count(rates.reorder);
       ++k) {  // swap a science packet with the next science packet
    const std::size_t i = pick([&](std::size_t c) {
      if (clean[c].type != PacketType::kScience) return false;
      std::size_t d = c + 1;
      while (d < m && clean[d].type != PacketType::kScience) ++d;
      return d < m && d - c <= 2 && freeAround(c, d);
    });
    if (i == m) break;
    std::size_t j = i + 1;
    while (clean[j].type != PacketType::kScience) ++j;
    take(i, j);
    f.fault[i] = Fault::kReorderFirst;
    f.fault[j] = Fault::kReorderSecond;
    ++f.injected[Fault::kReorderFirst];
  }
  for (int k = 0; k < rates.truncated; ++k) {
    // Cut to 7 .. L-1 octets, and only where the next packet is at least as long: the cut packet's
    // length field then points inside the next packet, so the reader skips the cut octets and
    // resynchronises on the next packet (ICD 1 framing; nothing else can frame it).
    const std::size_t i = pick([&](std::size_t c) {
      return freeAround(c, c) && c + 1 < m && clean[c + 1].bytes.size() >= clean[c].bytes.size();
    });
    if (i == m) break;
    take(i, i);
    f.fault[i] = Fault::kTruncated;
    f.truncatedTo[i] =
        std::uniform_int_distribution<int>(7, static_cast<int>(clean[i].bytes.size()) - 1)(rng);
    ++f.injected[Fault::kTruncated];
  }
  const std::pair<Fault, double> simple[] = {
      {Fault::kCrc, rates.crc}, {Fault::kLost, rates.lost}, {Fault::kDuplicate, rates.duplicate}};
  for (const auto& [kind, rate] : simple) {
    for (int k = 0; k < count(rate); ++k) {
      const std::size_t i = pick([&](std::size_t c) { return freeAround(c, c); });
      if (i == m) break;
      take(i, i);
      f.fault[i] = kind;
      ++f.injected[kind];
    }
  }
  for (int k = 0; k < rates.garbageRuns; ++k) {
    // Garbage octets all have the top bit set: no CCSDS version-0 header can start inside a run.
    const std::size_t i = pick([&](std::size_t c) { return freeAround(c, c); });
    if (i == m) break;
    take(i, i);
    const int len = std::uniform_int_distribution<int>(1, 40)(rng);
    for (int b = 0; b < len; ++b)
      f.garbageAfter[i].push_back(
          static_cast<std::uint8_t>(0x80 | std::uniform_int_distribution<int>(0, 127)(rng)));
    f.garbageOctets += static_cast<std::uint64_t>(len);
    if (len < static_cast<int>(telemetry::kPrimaryHeaderSize)) ++f.garbageMessagesShort;
  }
  // Wire images.
  for (std::size_t i = 0; i < m; ++i) {
    std::vector<std::uint8_t> bytes = clean[i].bytes;
    switch (f.fault[i]) {
      case Fault::kLost:
        continue;
      case Fault::kCrc: {
        // One flipped bit after the primary header (which frames the stream): the CRC fails.
        const std::size_t at = std::uniform_int_distribution<std::size_t>(
            telemetry::kPrimaryHeaderSize, bytes.size() - 1)(rng);
        bytes[at] ^= static_cast<std::uint8_t>(1u << std::uniform_int_distribution<int>(0, 7)(rng));
        break;
      }
      case Fault::kTruncated:
        bytes.resize(static_cast<std::size_t>(f.truncatedTo[i]));
        f.truncatedOctets += bytes.size();
        break;
      case Fault::kReorderFirst: {
        std::size_t j = i + 1;
        while (f.fault[j] != Fault::kReorderSecond) ++j;
        bytes = clean[j].bytes;  // the later packet goes out first ...
        break;
      }
      case Fault::kReorderSecond: {
        std::size_t j = i - 1;
        while (f.fault[j] != Fault::kReorderFirst) --j;
        bytes = clean[j].bytes;  // ... and the earlier one after it
        break;
      }
      default:
        break;
    }
    f.messages.push_back(bytes);
    if (f.fault[i] == Fault::kDuplicate) f.messages.push_back(bytes);
    if (!f.garbageAfter[i].empty()) f.messages.push_back(f.garbageAfter[i]);
  }
  for (const auto& msg : f.messages) f.file.insert(f.file.end(), msg.begin(), msg.end());
  f.clean = std::move(clean);
  return f;
}

}  // namespace staff::reliability
