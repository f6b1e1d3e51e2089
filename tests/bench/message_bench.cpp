// Benchmarks of the Protobuf mapping of waveform output (MessageBuilder, docs/topics.md): one
// second of HBR pipeline output (450 calibrated samples) to SR2 and GSE WaveformBlock messages
// (0.5 s blocks), serialised, as the daemon's worker does per packet; and the serialisation of one
// 225-sample block alone. Run: build/tests/bench/staff_bench_message.
#include <benchmark/benchmark.h>

#include <cmath>

#include "daemon/MessageBuilder.hpp"

namespace staff::transport {
namespace {

pipeline::PipelineOutput hbrSecond(std::uint64_t first) {
  pipeline::PipelineOutput po;
  for (int i = 0; i < 450; ++i) {
    pipeline::CalibratedSample s;
    s.sampleIndex = first + static_cast<std::uint64_t>(i);
    s.time = 54'000'000'000'000'000 + static_cast<core::Tt2000Ns>(s.sampleIndex) * 2'222'222;
    s.rate = core::BitRate::kHbr;
    s.segment = 1;
    const double x = std::sin(0.01 * static_cast<double>(s.sampleIndex));
    s.bSr2 = core::Vec3<core::frame::Sr2>(x, 0.5 * x, 0.25);
    s.dcSr2 = core::Vec3<core::frame::Sr2>(20.0, -3.0, 0.0);
    s.bGse = core::Vec3<core::frame::Gse>(0.3 * x, x, -0.25);
    s.dcGse = core::Vec3<core::frame::Gse>(10.0, 15.0, 3.0);
    s.spinPhaseRad = 0.1;
    s.spinPeriodS = 4.0;
    po.samples.push_back(s);
  }
  return po;
}

// args: spectra (0 off: waveform blocks and the DC cadence only; 1 on: also the Welch PSD).
void BM_WaveformBlockEncode(benchmark::State& state) {
  OutputSpec spec;
  if (state.range(0) == 0) spec.spectraIntervalS = 1e9;
  TopicSequencer seq;
  MessageBuilder mb(1, spec, HeaderContext{"bench", v1::REPLAY, "00", "11"}, seq);
  std::vector<OutgoingMessage> out;
  std::uint64_t first = 0, bytes = 0;
  for (auto _ : state) {
    state.PauseTiming();
    const auto po = hbrSecond(first);
    first += 450;
    out.clear();
    state.ResumeTiming();
    mb.add(po, false, out);
    for (const auto& m : out) bytes += m.payload.size();
  }
  state.SetItemsProcessed(state.iterations() * 450);
  state.SetBytesProcessed(static_cast<std::int64_t>(bytes));
}
BENCHMARK(BM_WaveformBlockEncode)->Arg(0)->Arg(1);

// SerializeToString of one filled 225-sample WaveformBlock (0.5 s of HBR), reused string.
void BM_WaveformBlockSerialize(benchmark::State& state) {
  v1::WaveformBlock b;
  b.mutable_header()->set_run_id("bench");
  b.mutable_header()->set_spacecraft(1);
  for (int i = 0; i < 225; ++i) {
    b.add_tt2000_ns(54'000'000'000'000'000 + i * 2'222'222);
    b.add_bx_nt(std::sin(0.1 * i));
    b.add_by_nt(std::cos(0.1 * i));
    b.add_bz_nt(0.25);
    b.add_quality(0);
  }
  std::string s;
  for (auto _ : state) {
    b.SerializeToString(&s);
    benchmark::DoNotOptimize(s.data());
  }
  state.SetItemsProcessed(state.iterations() * 225);
  state.SetBytesProcessed(state.iterations() * static_cast<std::int64_t>(s.size()));
}
BENCHMARK(BM_WaveformBlockSerialize);

}  // namespace
}  // namespace staff::transport

BENCHMARK_MAIN();
