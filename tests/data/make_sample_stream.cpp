// Writes the demo's sample raw packet file (ICD 1) and what decoding it must give.
//
// usage: staff_make_sample_stream OUT.dwp [EXPECTED.json]
//
// Four minutes from 2003-02-01T12:00:00Z, spin period 4 s, default APIDs (0x101..0x103):
//   0-120 s   NBR, 100-sample packets (4 s), 12-bit deltas; the packet at 48 s is lost on the way
//             (its sequence count is skipped): a gap of 100 samples;
//   120-180 s HBR, 450-sample packets (1 s): 12-bit deltas, then coarse deltas (q = 1) from 150 s,
//             then raw 16-bit words from 170 s; from 140.2 s to 140.7 s Bz steps up by 6000 counts,
//             faster than 12-bit deltas can follow: a few samples are flagged slew-limited;
//   180-240 s NBR again.
// Two rate changes, so four segments in all. One sun pulse per spin and an attitude packet every
// minute, interleaved in time order. The signal is a spin-modulated field (counts around mid-scale)
// with a 12 Hz wave at HBR and a little deterministic noise. EXPECTED.json holds the numbers the
// `staff decode` summary must show, derived from the construction above (checked by the
// decode_sample_stream test, tests/data/check_sample_stream.cmake).
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <numbers>
#include <string>
#include <vector>

#include "core/Time.hpp"
#include "telemetry/PacketEncoder.hpp"
#include "telemetry/RawFileReader.hpp"

namespace {

using namespace staff;
using telemetry::BitRate;
using telemetry::Compression;

constexpr std::int64_t kNs = core::kNsPerSecond;
constexpr double kSpinPeriodS = 4.0;
constexpr std::uint8_t kSc = 1;
constexpr std::uint16_t kScienceApid = 0x101, kSunApid = 0x102, kAttitudeApid = 0x103;

struct Timed {
  core::Tt2000Ns time;              // packet time (first sample, pulse, attitude validity)
  std::vector<std::uint8_t> bytes;  // the encoded packet
};

// Deterministic noise of a few counts (a 64-bit LCG; fixed seed).
class Noise {
 public:
  int next() {
    state_ = state_ * 6364136223846793005ULL + 1442695040888963407ULL;
    return static_cast<int>((state_ >> 33) % 7) - 3;
  }

 private:
  std::uint64_t state_ = 20030201;  // LCG state
};

std::uint16_t toCount(double v) {
  return static_cast<std::uint16_t>(std::clamp(std::lround(v), 0L, 65535L));
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2 || argc > 3) {
    std::fprintf(stderr, "usage: %s OUT.dwp [EXPECTED.json]\n", argv[0]);
    return 2;
  }
  const core::Tt2000Ns start = *core::parseUtcIso("2003-02-01T12:00:00Z");
  Noise noise;
  std::vector<Timed> packets;
  std::uint16_t seq = 0;
  std::uint64_t sciencePackets = 0, samples = 0, lostSamples = 0, flaggedRows = 0;

  // Science: (begin s, end s, rate, samples per packet).
  struct Run {
    int beginS, endS;
    BitRate rate;
    int n;
  };
  const Run runs[] = {
      {0, 120, BitRate::kNbr, 100}, {120, 180, BitRate::kHbr, 450}, {180, 240, BitRate::kNbr, 100}};
  for (const Run& run : runs) {
    const std::int64_t fs = core::sampleRateHz(run.rate);
    const int perPacketS = run.n / static_cast<int>(fs);
    for (int t = run.beginS; t < run.endS; t += perPacketS) {
      telemetry::ScienceHeader h;
      h.apid = kScienceApid;
      h.sequenceCount = seq++;
      h.t0 = start + t * kNs;
      h.spacecraft = kSc;
      h.rate = run.rate;
      h.compression = t >= 170 && t < 180   ? Compression::kRaw16
                      : t >= 150 && t < 180 ? Compression::kCoarseDelta12
                                            : Compression::kDelta12;
      h.shift = h.compression == Compression::kCoarseDelta12 ? 1 : 0;
      std::array<std::vector<std::uint16_t>, 3> x;
      for (auto& c : x) c.resize(static_cast<std::size_t>(run.n));
      for (int k = 0; k < run.n; ++k) {
        const double ts = t + static_cast<double>(k) / static_cast<double>(fs);
        const double phase = 2 * std::numbers::pi * ts / kSpinPeriodS;
        const double wave =
            run.rate == BitRate::kHbr ? 300 * std::sin(2 * std::numbers::pi * 12 * ts) : 0;
        const double step = ts >= 140.2 && ts < 140.7 ? 6000 : 0;
        x[0][k] = toCount(32768 + 8000 * std::cos(phase) + wave + noise.next());
        x[1][k] = toCount(32768 + 8000 * std::sin(phase) + noise.next());
        x[2][k] = toCount(36000 + 200 * std::sin(phase) + step + wave / 2 + noise.next());
      }
      std::array<telemetry::ComponentReconstruction, 3> rec;
      auto bytes = telemetry::encodeSciencePacket(h, {x[0], x[1], x[2]}, &rec);
      if (t == 48) {  // lost between the spacecraft and the ground
        lostSamples += static_cast<std::uint64_t>(run.n);
        continue;
      }
      for (int k = 0; k < run.n; ++k) {  // rows the decoder must flag (ICD 4)
        bool flagged = false;
        for (const auto& r : rec) {
          flagged |= r.slewLimited[k] || r.counts[k] == 0 || r.counts[k] == 65535;
        }
        flaggedRows += flagged ? 1 : 0;
      }
      ++sciencePackets;
      samples += static_cast<std::uint64_t>(run.n);
      packets.push_back({h.t0, std::move(bytes)});
    }
  }
  // Sun pulses: one per spin, the Sun crossing 0.3 s into each spin.
  std::uint64_t sunPackets = 0;
  for (int spin = 0; spin < 60; ++spin) {
    const core::Tt2000Ns t = start + static_cast<std::int64_t>((spin * kSpinPeriodS + 0.3) * kNs);
    packets.push_back({t, telemetry::encodeSunPulsePacket(
                              kSunApid, static_cast<std::uint16_t>(spin), t, kSc, 4'000'000)});
    ++sunPackets;
  }
  // Attitude: the spin axis drifts by a few millidegrees a minute.
  std::uint64_t attitudePackets = 0;
  for (int m = 0; m < 4; ++m) {
    const core::Tt2000Ns t = start + m * 60 * kNs;
    packets.push_back(
        {t, telemetry::encodeAttitudePacket(kAttitudeApid, static_cast<std::uint16_t>(m), t, kSc,
                                            123.4 + 0.002 * m, -62.1 - 0.001 * m)});
    ++attitudePackets;
  }
  std::stable_sort(packets.begin(), packets.end(),
                   [](const Timed& a, const Timed& b) { return a.time < b.time; });

  telemetry::RawFileWriter out(argv[1]);
  for (const Timed& p : packets) out.write(p.bytes);
  if (!out.flush() || !out.ok()) {
    std::fprintf(stderr, "cannot write %s\n", argv[1]);
    return 1;
  }
  std::printf(
      "wrote %s: %zu packets, %llu octets; SC1 2003-02-01T12:00:00Z + 240 s: NBR 0-120 s "
      "(packet at 48 s lost), HBR 120-180 s (12-bit, coarse q=1, raw), NBR 180-240 s; "
      "%llu sun pulses, %llu attitude packets\n",
      argv[1], packets.size(), static_cast<unsigned long long>(out.bytesWritten()),
      static_cast<unsigned long long>(sunPackets),
      static_cast<unsigned long long>(attitudePackets));

  if (argc == 3) {
    std::FILE* f = std::fopen(argv[2], "w");
    if (!f) {
      std::fprintf(stderr, "cannot write %s\n", argv[2]);
      return 1;
    }
    // Segments: the first, the sequence jump at the lost packet, two rate changes.
    std::fprintf(
        f,
        "{\"bytes\":%llu,\"packets\":%zu,\"accepted\":{\"science\":%llu,\"sun_pulse\":%llu,"
        "\"attitude\":%llu},\"rejected_total\":0,\"segments\":4,\"gaps\":3,"
        "\"missing_samples\":%llu,\"samples\":%llu,\"skipped_bytes\":0,\"flagged_rows\":%llu}\n",
        static_cast<unsigned long long>(out.bytesWritten()), packets.size(),
        static_cast<unsigned long long>(sciencePackets),
        static_cast<unsigned long long>(sunPackets),
        static_cast<unsigned long long>(attitudePackets),
        static_cast<unsigned long long>(lostSamples), static_cast<unsigned long long>(samples),
        static_cast<unsigned long long>(flaggedRows));
    std::fclose(f);
  }
  return 0;
}
