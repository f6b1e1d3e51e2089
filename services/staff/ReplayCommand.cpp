// staff replay FILE --to ENDPOINT: pushes a raw packet file to a daemon at its recorded pace times
// X.
#include <zmq.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <string>
#include <thread>

#include "common/Args.hpp"
#include "common/Json.hpp"
#include "common/SignalStop.hpp"
#include "journal/FileReplaySource.hpp"
#include "staff/Commands.hpp"
#include "staff/PushSocket.hpp"
#include "staff/TelemetryOptions.hpp"

namespace staff::cli {
namespace {

constexpr const char* kHelp =
    R"(usage: staff replay FILE --to ENDPOINT [--speed X|max] [--start T] [--stop T] [--loop]
                    [--max-gap S] [--bind] [--linger S] [--max-skipped-fraction F] [--quiet]

Sends the packets of a raw packet file (ICD 1), one per ZeroMQ message, on a PUSH socket connected
to ENDPOINT (a daemon's PULL input: tcp://host:port or ipc:///path), paced by the packets' own CUC
times (science, sun pulse and attitude packets on one clock) at X times real time. Damaged packets
are sent too (the daemon counts them); garbage between packets is not.

  --to ENDPOINT   where to send (connect; with --bind, bind there instead)
  --speed X|max   X times real time (default 1); max: as fast as the receiver takes them
  --start T       only packets with time >= T; T is TT2000 ns or UTC (2025-10-01T12:00:00Z)
  --stop T        only packets with time < T
  --loop          start again at the end of the file (until SIGINT/SIGTERM)
  --max-gap S     shorten silences in the recording longer than S seconds to S (default: keep)
  --linger S      at the end, wait up to S seconds for unsent packets (default 10)
  --max-skipped-fraction F  more octets belonging to no packet than this fraction of the file
                  is wrong input (default 0.1)
  --allow-cut-ends  FILE is a byte range of a longer recording: a packet cut at its start or end
                  is skipped, not an error
  --quiet         no progress lines

Progress (percent of the file, packets, packets/s, skipped octets) goes to stderr at most once a
second, also while garbage is being skipped, and a JSON summary line at the end. Exit status 0
when the file was sent (or SIGINT/SIGTERM stopped it after packets were sent); 1 when it is wrong
input (no valid packet: "no CCSDS packet found in the first 64 KiB; this looks like ...", cut
mid-packet, too much garbage) or when no receiver accepted a connection at ENDPOINT before the
linger ran out (nothing was delivered).
)";

// Connections that completed the ZMTP handshake on a socket (a monitor on it): a receiver took
// them.
class HandshakeMonitor {
 public:
  HandshakeMonitor(void* ctx, void* socket) {
    if (zmq_socket_monitor(socket, "inproc://staff-replay-monitor",
                           ZMQ_EVENT_HANDSHAKE_SUCCEEDED) != 0)
      return;
    pair_ = zmq_socket(ctx, ZMQ_PAIR);
    const int linger = 0;
    zmq_setsockopt(pair_, ZMQ_LINGER, &linger, sizeof linger);
    zmq_connect(pair_, "inproc://staff-replay-monitor");
  }
  ~HandshakeMonitor() {
    if (pair_) zmq_close(pair_);
  }
  HandshakeMonitor(const HandshakeMonitor&) = delete;
  HandshakeMonitor& operator=(const HandshakeMonitor&) = delete;

  // Takes the events that arrived within `timeoutMs`; true once any handshake succeeded.
  bool accepted(int timeoutMs) {
    if (!pair_) return true;  // no monitor: cannot tell, assume delivered
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeoutMs);
    while (handshakes_ == 0) {
      zmq_msg_t event;
      zmq_msg_init(&event);
      const int left =
          static_cast<int>(std::max<long>(0, std::chrono::duration_cast<std::chrono::milliseconds>(
                                                 deadline - std::chrono::steady_clock::now())
                                                 .count()));
      zmq_pollitem_t item{pair_, 0, ZMQ_POLLIN, 0};
      if (zmq_poll(&item, 1, left) <= 0 || zmq_msg_recv(&event, pair_, ZMQ_DONTWAIT) < 0) {
        zmq_msg_close(&event);
        break;
      }
      if (zmq_msg_size(&event) >= 2) ++handshakes_;  // the event frame; the address frame follows
      while (zmq_msg_more(&event)) {
        zmq_msg_close(&event);
        zmq_msg_init(&event);
        zmq_msg_recv(&event, pair_, 0);
      }
      zmq_msg_close(&event);
    }
    return handshakes_ > 0;
  }

 private:
  void* pair_ = nullptr;
  int handshakes_ = 0;
};

// --speed, --start, --stop, --loop and --max-gap, validated.
transport::ReplayOptions replayOptionsFromArgs(const Args& args) {
  transport::ReplayOptions options;
  if (auto s = args.option("speed")) options.speed = transport::parseReplaySpeed(*s);
  if (auto s = args.option("start")) options.start = transport::parseTimeBound(*s, "--start");
  if (auto s = args.option("stop")) options.stop = transport::parseTimeBound(*s, "--stop");
  options.loop = args.flag("loop") ? transport::LoopMode::kLoop : transport::LoopMode::kOnce;
  options.maxGapS = args.number("max-gap", 0.0);
  options.validate();
  return options;
}

// The progress lines on stderr (the source calls it at most once a second), unless --quiet.
struct ProgressPrinter {
  bool quiet;
  std::chrono::steady_clock::time_point lastTime;
  std::uint64_t lastPackets = 0;

  void operator()(const transport::ReplayProgress& p) {
    if (quiet || p.finished) return;
    const auto now = std::chrono::steady_clock::now();
    const double dt = std::chrono::duration<double>(now - lastTime).count();
    const double rate = dt > 0 ? static_cast<double>(p.packets - lastPackets) / dt : 0.0;
    lastTime = now;
    lastPackets = p.packets;
    std::fprintf(stderr,
                 "staff replay: %5.1f%% %llu packets %.1f packets/s %llu octets skipped%s\n",
                 100.0 * p.fraction(), static_cast<unsigned long long>(p.packets), rate,
                 static_cast<unsigned long long>(p.skippedBytes),
                 p.loops ? (" loop " + std::to_string(p.loops)).c_str() : "");
  }
};

// The JSON summary on stderr at the end (without "delivered", which the caller adds).
JsonObject replaySummary(const std::string& path, const std::string& endpoint, std::uint64_t sent,
                         std::uint64_t bytes, double seconds,
                         const transport::ReplayOptions& options,
                         const transport::FileReplaySource& source) {
  const auto p = source.progress();
  const auto rs = source.readStats();
  JsonObject summary;
  summary.add("file", path)
      .add("to", endpoint)
      .add("packets", sent)
      .add("bytes", bytes)
      .add("out_of_bounds", p.outOfBounds)
      .add("loops", p.loops)
      .add("skipped_bytes", rs.skippedBytes)
      .add("resyncs", rs.resyncs)
      .add("truncated_tail_bytes", rs.truncatedTailBytes)
      .add("seconds", seconds)
      .add("packets_per_second", seconds > 0 ? static_cast<double>(sent) / seconds : 0.0)
      .add("interrupted", stopRequested());
  if (std::isfinite(options.speed))
    summary.add("speed", options.speed);
  else
    summary.add("speed", "max");
  return summary;
}

// Connects (or with --bind binds) the PUSH socket, with the linger for unsent packets at close.
bool attachPush(PushSocket& push, const std::string& endpoint, bool bind, int lingerMs) {
  zmq_setsockopt(push.socket, ZMQ_LINGER, &lingerMs, sizeof lingerMs);
  const int rc =
      bind ? zmq_bind(push.socket, endpoint.c_str()) : zmq_connect(push.socket, endpoint.c_str());
  if (rc != 0) {
    std::fprintf(stderr, "staff replay: cannot %s %s: %s\n", bind ? "bind" : "connect",
                 endpoint.c_str(), zmq_strerror(zmq_errno()));
    return false;
  }
  return true;
}

}  // namespace

int replayCommand(int argc, char** argv) {
  Args args(argc, argv, 2, {"help", "loop", "bind", "quiet", "allow-cut-ends"},
            {"to", "speed", "start", "stop", "max-gap", "linger", "max-skipped-fraction"});
  if (args.flag("help")) {
    std::fputs(kHelp, stdout);
    return 0;
  }
  if (args.positionals().size() != 1) throw UsageError("give exactly one FILE");
  const std::string path = args.positionals()[0];
  const std::string endpoint = args.require("to");
  const transport::ReplayOptions options = replayOptionsFromArgs(args);
  const double lingerS = args.number("linger", 10.0);
  if (!(lingerS >= 0.0) || !std::isfinite(lingerS)) throw UsageError("--linger needs seconds >= 0");
  const telemetry::RawInputPolicy policy = rawInputPolicyFromArgs(args);

  using Clock = std::chrono::steady_clock;
  const auto t0 = Clock::now();
  ProgressPrinter printer{args.flag("quiet"), t0};
  auto onProgress = [&printer](const transport::ReplayProgress& p) { printer(p); };
  transport::FileReplaySource source(path, options, onProgress);

  PushSocket push;
  HandshakeMonitor monitor(push.context.handle(), push.socket);
  const int linger = static_cast<int>(std::llround(lingerS * 1000.0));
  if (!attachPush(push, endpoint, args.flag("bind"), linger)) return 1;
  installStopSignals();
  // A read that waits (a FIFO without data) or skips (an endless input with no packet) is ended
  // by the source's own stop, which the signal flag cannot reach: this thread passes it on.
  std::atomic<bool> finished{false};
  std::thread stopper([&] {
    while (!finished.load() && !stopRequested())
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    if (stopRequested()) source.stop();
  });

  std::vector<std::uint8_t> packet;
  std::uint64_t sent = 0, bytes = 0;
  while (!stopRequested()) {
    if (!source.next(packet, 200)) {
      if (source.done()) break;
      continue;
    }
    if (!sendPacket(push.socket, packet)) break;
    ++sent;
    bytes += packet.size();
  }
  finished.store(true);
  stopper.join();
  const double seconds = std::chrono::duration<double>(Clock::now() - t0).count();
  JsonObject summary = replaySummary(path, endpoint, sent, bytes, seconds, options, source);
  // Delivered at all? A receiver that completed a connection took the packets (PUSH tells no more);
  // none within the linger means every packet sent is dropped at the end.
  const bool delivered = sent == 0 || monitor.accepted(stopRequested() ? 0 : linger);
  if (!delivered) {
    const int none = 0;  // the linger ran out already: the socket's close need not wait again
    zmq_setsockopt(push.socket, ZMQ_LINGER, &none, sizeof none);
  }
  summary.add("delivered", delivered);
  std::fprintf(stderr, "%s\n", summary.str().c_str());
  if (source.inputError()) {
    std::fprintf(stderr, "staff replay: read error on %s\n", path.c_str());
    return 1;
  }
  telemetry::RawInputReport report = source.inputReport();
  if (auto problem = telemetry::rawInputProblem(report, policy)) {
    std::fprintf(stderr, "staff replay: %s: %s\n", path.c_str(), problem->c_str());
    return 1;
  }
  if (!delivered) {
    std::fprintf(stderr,
                 "staff replay: nothing was accepted downstream: no receiver completed a "
                 "connection at %s within "
                 "the linger (%.1f s); the %llu packets sent were not delivered\n",
                 endpoint.c_str(), lingerS, static_cast<unsigned long long>(sent));
    return 1;
  }
  return 0;
}

}  // namespace staff::cli
