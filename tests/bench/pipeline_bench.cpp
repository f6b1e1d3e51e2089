// The live daemon's work per science packet, as one staffd worker does it (src/daemon/
// SpacecraftWorker.cpp): SpacecraftPipeline::push of a one-second HBR packet in kLow latency (every
// complete window at once), and in the messages variants the Protobuf mapping by MessageBuilder
// with the live block cut. This is the processing part of the daemon's latency metric
// (docs/performance.md, "Latency"); queueing and the ZeroMQ send come on top.
//
// Per iteration: a fresh pipeline (prepare() outside the timing, as staffd does before it is ready)
// takes a 120 s CAA HBR stream of one spacecraft (tests/pipeline/AnalyticStream.hpp: sun pulses,
// attitude, 1 s packets); only the packets after the first Nkern samples (and two more) are timed,
// one by one (manual time), so the figure is the steady state of a live stream. Counters: us per
// packet (median of the packets of the iteration) and the max over the iteration. The cold variant
// evicts the caches between packets (what a second of idle does in the daemon).
// Run: build/tests/bench/staff_bench_pipeline (deploy/bench.sh runs it with repetitions).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <vector>

#include "daemon/MessageBuilder.hpp"
#include "pipeline/PipelineTestSupport.hpp"

namespace staff::pipeline {
namespace {

using Clock = std::chrono::steady_clock;

struct LiveStream {
  std::vector<std::vector<telemetry::FrontEndItem>> perPacket;  // front-end items of each packet
  std::vector<std::size_t> samples;                             // science samples in each packet
};

const LiveStream& liveStream() {
  static const LiveStream s = [] {
    testing::StreamSpec spec;
    spec.segments = {testing::StreamSegment{core::BitRate::kHbr, 120.0, 0.0}};
    spec.tones = {testing::FieldTone{Eigen::Vector3cd(2.0, 1.0, 0.5), 1.3}};
    const frames::FrameChain chain{frames::FrameChainConfig{}};
    const auto stream = testing::makeStream(spec, chain);
    telemetry::TelemetryFrontEnd fe(telemetry::ApidMap::defaults());
    LiveStream out;
    for (const auto& bytes : stream.packets) {
      std::vector<telemetry::FrontEndItem> items;
      fe.push(bytes, items);
      std::size_t n = 0;
      for (const auto& it : items)
        if (const auto* t = std::get_if<telemetry::TrackedScience>(&it)) n += t->packet.n;
      out.perPacket.push_back(std::move(items));
      out.samples.push_back(n);
    }
    return out;
  }();
  return s;
}

// args: messages (0: pipeline only; 1: pipeline + MessageBuilder, GSE and spectra on as
// configured), cold (1: 16 MiB written between packets, untimed, as the second of idle and the
// other spacecraft's workers of a real-time daemon leave the caches), prepared (1:
// SpacecraftPipeline::prepareNextBlock between packets, untimed, as staffd's workers do in their
// idle time).
void BM_LivePacket(benchmark::State& state) {
  const bool messages = state.range(0) != 0;
  const bool cold = state.range(1) != 0;
  const bool prepared = state.range(2) != 0;
  std::vector<std::uint64_t> evict(cold ? (16u << 20) / sizeof(std::uint64_t) : 0);
  const LiveStream& stream = liveStream();
  const RateCalibrations cals = testing::calibrationsFor(1);
  const std::size_t warmupSamples = static_cast<std::size_t>(cals.hbr->params().nkern);
  PipelineConfig pc;
  pc.deconvolver.latency = calibration::DeconvolverLatency::kLow;
  std::vector<double> us;
  double maxUs = 0.0, medianSum = 0.0;
  std::int64_t samples = 0;
  for (auto _ : state) {
    SpacecraftPipeline pipe(pc, cals);
    pipe.prepare();
    transport::TopicSequencer seq;
    transport::MessageBuilder builder(1, transport::OutputSpec{},
                                      transport::HeaderContext{"bench", v1::LIVE, "00", "11"}, seq);
    PipelineOutput po;
    std::vector<transport::OutgoingMessage> msgs;
    us.clear();
    double timed = 0.0;
    std::size_t samplesSeen = 0, afterFill = 0;
    for (std::size_t p = 0; p < stream.perPacket.size(); ++p) {
      if (prepared) pipe.prepareNextBlock();
      for (std::size_t i = 0; i < evict.size(); i += 8)
        evict[i] += p;  // one write per 64-byte line
      benchmark::ClobberMemory();
      const auto t0 = Clock::now();
      for (const auto& it : stream.perPacket[p]) pipe.push(it, po);
      if (messages) builder.add(po, true, msgs);
      const double dt = std::chrono::duration<double>(Clock::now() - t0).count();
      benchmark::DoNotOptimize(po.samples.data());
      po.clear();
      msgs.clear();
      const std::size_t n = stream.samples[p];
      samplesSeen += n;
      // Not timed: packets without samples, and those up to two after the first Nkern samples (the
      // kernel filling, then the segment's edge windows).
      if (n == 0 || samplesSeen <= warmupSamples || ++afterFill <= 2) continue;
      timed += dt;
      us.push_back(1e6 * dt);
      samples += static_cast<std::int64_t>(n);
    }
    state.SetIterationTime(timed);
    std::sort(us.begin(), us.end());
    medianSum += us[us.size() / 2];
    maxUs = std::max(maxUs, us.back());
  }
  state.SetItemsProcessed(samples);
  state.counters["us_per_packet_median"] = medianSum / static_cast<double>(state.iterations());
  state.counters["us_per_packet_max"] = maxUs;
}
BENCHMARK(BM_LivePacket)
    ->ArgNames({"messages", "cold", "prepared"})
    ->ArgsProduct({{0, 1}, {0, 1}, {0, 1}})
    ->UseManualTime()
    ->Unit(benchmark::kMillisecond)
    ->Iterations(3);

}  // namespace
}  // namespace staff::pipeline

BENCHMARK_MAIN();
