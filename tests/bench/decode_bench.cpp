// Decode throughput (Google Benchmark) in component samples per second: the full
// PacketDecoder::decode path (header checks, CRC, decompression, flags) for each compression mode,
// at the largest packet (4096 samples) and at a realistic HBR packet (450 samples, one second),
// plus the CRC and the block decoder alone to show where the time goes. docs/performance.md has the
// figures.
#include <benchmark/benchmark.h>

#include <cmath>
#include <numbers>
#include <vector>

#include "core/Error.hpp"
#include "telemetry/Crc16.hpp"
#include "telemetry/PacketDecoder.hpp"
#include "telemetry/PacketEncoder.hpp"

namespace {

using namespace staff::telemetry;

// An HBR science packet of n samples per component: a spin tone, a 12 Hz wave and a little noise
// around mid-scale, so the deltas are small and varied as in flight (fixed LCG seed).
std::vector<std::uint8_t> makePacket(Compression c, int n) {
  std::array<std::vector<std::uint16_t>, 3> x;
  std::uint64_t lcg = 12345;
  for (int comp = 0; comp < 3; ++comp) {
    x[comp].resize(static_cast<std::size_t>(n));
    for (int k = 0; k < n; ++k) {
      lcg = lcg * 6364136223846793005ULL + 1442695040888963407ULL;
      const double t = k / 450.0;
      const double v = 32768 + 8000 * std::cos(2 * std::numbers::pi * t / 4.0 + comp) +
                       400 * std::sin(2 * std::numbers::pi * 12 * t) +
                       static_cast<double>((lcg >> 33) % 41) - 20;
      x[comp][k] = static_cast<std::uint16_t>(std::lround(v));
    }
  }
  ScienceHeader h;
  h.apid = 0x101;
  h.spacecraft = 1;
  h.rate = BitRate::kHbr;
  h.compression = c;
  h.shift = c == Compression::kCoarseDelta12 ? 2 : 0;
  h.t0 = 100'000'000'000'000'000;
  return encodeSciencePacket(h, {x[0], x[1], x[2]});
}

void setCounters(benchmark::State& state, int n, std::size_t packetBytes) {
  state.SetItemsProcessed(state.iterations() * 3 * n);  // component samples
  state.SetBytesProcessed(state.iterations() * static_cast<std::int64_t>(packetBytes));
}

// Full path: PacketDecoder::decode, CRC included. Args: compression code, n.
void BM_Decode(benchmark::State& state) {
  const auto c = static_cast<Compression>(state.range(0));
  const int n = static_cast<int>(state.range(1));
  const auto packet = makePacket(c, n);
  PacketDecoder decoder(ApidMap::defaults());
  STAFF_ASSERT(decoder.decode(packet).ok, "benchmark packet decodes");
  for (auto _ : state) {
    const DecodeStatus st = decoder.decode(packet);
    benchmark::DoNotOptimize(st);
    benchmark::DoNotOptimize(decoder.science().counts[2].data());
  }
  setCounters(state, n, packet.size());
}
BENCHMARK(BM_Decode)->ArgNames({"compression", "n"})->ArgsProduct({{0, 1, 2}, {4096, 450}});

// The three component blocks alone (no header, no CRC).
void BM_DecodeBlocksOnly(benchmark::State& state) {
  const auto c = static_cast<Compression>(state.range(0));
  const int n = static_cast<int>(state.range(1));
  const auto packet = makePacket(c, n);
  const std::span<const std::uint8_t> blocks(packet.data() + 19, packet.size() - 19 - kCrcSize);
  SciencePacket out;
  const int shift = c == Compression::kCoarseDelta12 ? 2 : 0;
  for (auto _ : state) {
    const DecodeStatus st = decodeScienceBlocks(blocks, c, shift, n, out);
    benchmark::DoNotOptimize(st);
    benchmark::DoNotOptimize(out.counts[2].data());
  }
  setCounters(state, n, packet.size());
}
BENCHMARK(BM_DecodeBlocksOnly)->ArgNames({"compression", "n"})->ArgsProduct({{0, 1, 2}, {4096}});

// CRC-16 over one 4096-sample 12-bit-delta packet.
void BM_Crc16(benchmark::State& state) {
  const auto packet = makePacket(Compression::kDelta12, 4096);
  for (auto _ : state) {
    benchmark::DoNotOptimize(crc16CcittFalse(packet));
  }
  state.SetBytesProcessed(state.iterations() * static_cast<std::int64_t>(packet.size()));
}
BENCHMARK(BM_Crc16);

}  // namespace

BENCHMARK_MAIN();
