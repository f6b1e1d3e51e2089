// staffd: the STAFF-SC streaming calibration daemon (docs/operations.md). Wiring only.
#include <chrono>
#include <cstdio>
#include <exception>
#include <string>
#include <thread>

#include "common/Args.hpp"
#include "common/SignalStop.hpp"
#include "core/Error.hpp"
#include "transport/CurveKeys.hpp"
#include "transport/Daemon.hpp"
#include "transport/DaemonConfig.hpp"

namespace {

constexpr const char* kHelp = R"(usage: staffd [--config FILE] [options]
       staffd --check-config FILE
       staffd --replay FILE [--speed X|max] [--start T] [--stop T] [--config FILE]

The STAFF-SC streaming calibration daemon: raw CCSDS packets in (ZeroMQ PULL/SUB, one packet per
message), calibrated SR2/GSE waveforms, spin-plane DC field, spectra, events and status out
(one ZeroMQ XPUB socket, messages [topic][protobuf]), Prometheus metrics on /metrics with
/healthz and /readyz.

  --config FILE         configuration (text-format proto/staff/v1/config.proto);
                        default config/staffd.textproto
  --check-config FILE   validate FILE, print the effective configuration, exit
  --replay FILE         run a raw packet file through the same pipeline (mode REPLAY in every
                        header), then exit when everything is published
  --speed X|max         replay pace: X times the recorded rate, or as fast as possible (default max)
  --start T, --stop T   replay only packets in [T, T) (UTC ISO 8601 or TT2000 ns)
  --input ENDPOINT      replace the configured inputs by one PULL socket bound at ENDPOINT
  --output ENDPOINT     override output.endpoint (tcp://127.0.0.1:0 style ports: use '*')
  --metrics HOST:PORT   override metrics.address (port 0: ephemeral)
  --preset caa|themis|staff  override calibration.preset
  --version             print the version

SIGINT/SIGTERM: stop ingest, flush every pipeline (edge outputs), publish, exit 0.
)";

}  // namespace

int main(int argc, char** argv) {
  using namespace staff;
  try {
    cli::Args args(argc, argv, 1, {"help", "version"},
                   {"config", "check-config", "replay", "speed", "start", "stop", "input", "output", "metrics", "preset"});
    if (args.flag("help")) {
      std::fputs(kHelp, stdout);
      return 0;
    }
    if (args.flag("version")) {
      std::printf("staffd %s\n", STAFF_VERSION);
      return 0;
    }
    if (!args.positionals().empty()) throw cli::UsageError("unexpected argument '" + args.positionals()[0] + "'");
    if (auto check = args.option("check-config")) {
      const auto cfg = transport::loadDaemonConfig(*check, args.option("preset").value_or(""));
      std::fputs(transport::effectiveConfigText(cfg).c_str(), stdout);
      std::fprintf(stderr, "staffd: %s is valid\n", check->c_str());
      return 0;
    }
    transport::DaemonOptions opt;
    opt.version = STAFF_VERSION;
    opt.config = transport::loadDaemonConfig(args.option("config").value_or("config/staffd.textproto"),
                                             args.option("preset").value_or(""));
    if (auto in = args.option("input")) {
      transport::ZmqSourceConfig z;
      z.endpoint = *in;
      z.kind = transport::SocketKind::kPull;
      z.attach = transport::Attach::kBind;
      z.validate("--input");
      opt.config.inputs = {z};
    }
    if (auto out = args.option("output")) opt.config.publisher.endpoint = *out;
    if (auto m = args.option("metrics")) opt.config.metrics.address = *m;
    if (auto replay = args.option("replay")) {
      opt.replayFile = *replay;
      opt.replay.speed = transport::parseReplaySpeed(args.option("speed").value_or("max"));
      if (auto s = args.option("start")) opt.replay.start = transport::parseTimeBound(*s, "--start");
      if (auto s = args.option("stop")) opt.replay.stop = transport::parseTimeBound(*s, "--stop");
      opt.replay.validate();
    } else if (opt.config.inputs.empty()) {
      throw cli::UsageError("no input: configure inputs { ... }, or give --input ENDPOINT or --replay FILE");
    }
    for (const auto& in : opt.config.inputs)
      if (in.curve.enabled)
        std::fprintf(stderr, "staffd: input %s: CURVE, server public key %s, %zu allowed client keys\n",
                     in.endpoint.c_str(), transport::z85(in.curve.publicKey).c_str(), in.curve.allowed.size());
    if (opt.config.publisher.curve.enabled)
      std::fprintf(stderr, "staffd: output: CURVE, server public key %s, %zu allowed client keys\n",
                   transport::z85(opt.config.publisher.curve.publicKey).c_str(), opt.config.publisher.curve.allowed.size());
    transport::Daemon daemon(std::move(opt));
    cli::installStopSignals();
    std::fprintf(stderr, "staffd: run %s, publishing on %s, metrics on port %u, inputs:", daemon.runId().c_str(),
                 daemon.outputEndpoint().c_str(), static_cast<unsigned>(daemon.metricsPort()));
    for (const auto& e : daemon.inputEndpoints()) std::fprintf(stderr, " %s", e.c_str());
    std::fprintf(stderr, "\n");
    int status = 0;
    std::thread runner([&] { status = daemon.run(); });
    std::atomic<bool> finished{false};
    std::thread watcher([&] {
      while (!finished.load()) {
        if (cli::stopRequested()) {
          std::fprintf(stderr, "staffd: signal %d: stopping ingest, flushing pipelines\n", cli::stopSignal());
          daemon.stop();
          break;
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(50));
      }
    });
    runner.join();
    finished.store(true);
    watcher.join();
    std::fprintf(stderr, "staffd: stopped cleanly\n");
    return status;
  } catch (const cli::UsageError& e) {
    std::fprintf(stderr, "staffd: %s (see staffd --help)\n", e.what());
    return 2;
  } catch (const transport::ConfigFileError& e) {
    std::fprintf(stderr, "staffd: configuration error: %s\n", e.what());
    return 2;
  } catch (const core::ConfigError& e) {
    std::fprintf(stderr, "staffd: configuration error: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "staffd: %s\n", e.what());
    return 1;
  }
}
