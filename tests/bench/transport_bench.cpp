// Transport benchmarks (real timing, kept out of the tests): publisher throughput to one reading
// subscriber over loopback tcp, and how closely a paced replay follows its schedule.
#include <benchmark/benchmark.h>

#include <thread>
#include <zmq.hpp>

#include "journal/FileReplaySource.hpp"
#include "net/Publisher.hpp"
#include "support/TestSupport.hpp"

namespace staff::transport {
namespace {

void BM_PublisherThroughput(benchmark::State& state) {
  const int messages = 20000;
  const std::string payload(static_cast<std::size_t>(state.range(0)), 'p');
  for (auto _ : state) {
    PublisherConfig c = PublisherConfig::defaults();
    c.endpoint = "tcp://127.0.0.1:*";
    c.queueCapacity = 100000;
    Publisher pub(c);
    zmq::context_t ctx;
    zmq::socket_t sub(ctx, zmq::socket_type::sub);
    sub.set(zmq::sockopt::subscribe, "");
    sub.set(zmq::sockopt::rcvhwm, 0);
    sub.connect(pub.endpoint());
    while (pub.stats().subscriptions == 0)
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    const auto t0 = std::chrono::steady_clock::now();
    std::chrono::steady_clock::time_point lastAt = t0;
    int got = 0;
    std::thread reader([&] {
      zmq::message_t m;
      zmq::pollitem_t item{sub.handle(), 0, ZMQ_POLLIN, 0};
      while (got < messages && zmq::poll(&item, 1, std::chrono::milliseconds(500)) > 0) {
        (void)sub.recv(m);
        (void)sub.recv(m);
        ++got;
        lastAt = std::chrono::steady_clock::now();
      }
    });
    for (int i = 0; i < messages; ++i) pub.publish("staff.sc1.wf.sr2", payload);
    reader.join();
    state.SetIterationTime(std::chrono::duration<double>(lastAt - t0).count());
    // A burst faster than the I/O thread drains fills even a reading subscriber's pipe: counted.
    state.counters["received"] = got;
    state.counters["counted_drops"] = static_cast<double>(pub.stats().total().dropped());
  }
  state.SetItemsProcessed(state.iterations() * messages);
  state.SetBytesProcessed(state.iterations() * messages * state.range(0));
}
BENCHMARK(BM_PublisherThroughput)
    ->Arg(256)
    ->Arg(8192)
    ->UseManualTime()
    ->Unit(benchmark::kMillisecond);

// Lateness of each packet against its schedule: wall time since the first packet minus
// (latest packet time so far - first packet time) / speed.
void BM_ReplayPacingLateness(benchmark::State& state) {
  test::TempDir dir;
  const auto packets = test::makeStream(9);
  const std::string path = dir.file("s.raw");
  test::writeBytes(path, test::concatenate(packets));
  const double speed = static_cast<double>(state.range(0));
  double maxLateMs = 0, sumLateMs = 0;
  std::int64_t n = 0;
  for (auto _ : state) {
    ReplayOptions o;
    o.speed = speed;
    FileReplaySource source(path, o);
    std::vector<std::uint8_t> p;
    std::optional<core::Tt2000Ns> first, latest;
    std::chrono::steady_clock::time_point wall0;
    while (!source.done()) {
      if (!source.next(p, 1000)) continue;
      const auto now = std::chrono::steady_clock::now();
      const auto t = *trustedPacketTime(p);
      if (!first) {
        first = latest = t;
        wall0 = now;
      }
      latest = std::max(*latest, t);
      const double expectedMs = static_cast<double>(*latest - *first) / 1e6 / speed;
      const double lateMs =
          std::chrono::duration<double, std::milli>(now - wall0).count() - expectedMs;
      maxLateMs = std::max(maxLateMs, lateMs);
      sumLateMs += lateMs;
      ++n;
    }
  }
  state.counters["max_late_ms"] = maxLateMs;
  state.counters["mean_late_ms"] = n ? sumLateMs / static_cast<double>(n) : 0.0;
}
BENCHMARK(BM_ReplayPacingLateness)->Arg(10)->Arg(100)->Iterations(2)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace staff::transport

BENCHMARK_MAIN();
