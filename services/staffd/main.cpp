// staffd: the STAFF-SC streaming calibration daemon (docs/operations.md). Wiring only.
#include <chrono>
#include <cstdio>
#include <exception>
#include <string>
#include <thread>

#include "calibration/KernelDesign.hpp"
#include "common/Args.hpp"
#include "common/SignalStop.hpp"
#include "core/Error.hpp"
#include "net/CurveKeys.hpp"
#include "daemon/Daemon.hpp"
#include "config/DaemonCalibrations.hpp"
#include "config/DaemonConfig.hpp"
#include "ops/Log.hpp"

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
  --check-config FILE   validate FILE as a start would (tables loaded, kernels designed, journal
                        directory writable), print the effective configuration; exit 0 valid,
                        2 invalid (the message names the field), 1 another error
  --replay FILE         run a raw packet file through the same pipeline (mode REPLAY in every
                        header), then exit when everything is published: 0, or 1 when the file
                        is wrong input (no valid packet, cut mid-packet, too much garbage)
  --speed X|max         replay pace: X times the recorded rate, or as fast as possible (default max)
  --start T, --stop T   replay only packets in [T, T) (UTC ISO 8601 or TT2000 ns)
  --max-skipped-fraction F  replay: more skipped octets (garbage) than this fraction of the file
                        is wrong input (default 0.1)
  --input ENDPOINT      replace the configured inputs by one PULL socket bound at ENDPOINT; it
                        keeps the CURVE settings of the configured inputs
  --insecure-input      with --input: no CURVE on it even when the inputs have it (logged)
  --output ENDPOINT     override output.endpoint (tcp://127.0.0.1:0 style ports: use '*')
  --metrics HOST:PORT   override metrics.address (port 0: ephemeral)
  --preset caa|themis|staff  override calibration.preset
  --version             print the version

SIGINT/SIGTERM: stop ingest, flush every pipeline (edge outputs), publish, exit 0 (a replay
stopped before its file held a packet: 1).
)";

}  // namespace

int main(int argc, char** argv) {
  using namespace staff;
  try {
    cli::Args args(argc, argv, 1, {"help", "version", "insecure-input"},
                   {"config", "check-config", "replay", "speed", "start", "stop", "input", "output",
                    "metrics", "preset", "max-skipped-fraction"});
    if (args.flag("help")) {
      std::fputs(kHelp, stdout);
      return 0;
    }
    if (args.flag("version")) {
      std::printf("staffd %s\n", STAFF_VERSION);
      return 0;
    }
    if (!args.positionals().empty()) throw cli::UsageError("unexpected argument '" + args.positionals()[0] + "'");
    // Least-squares kernel designs kept beside the FFTW wisdom: a second start designs nothing.
    calibration::setKernelCache(
        {calibration::defaultKernelCacheDirectory(), [](const std::string& m) {
           std::fprintf(stderr, "staffd: warning: %s\n", m.c_str());
         }});
    if (auto check = args.option("check-config")) {
      // The start's own checks: the file, every section, the journal directory (loadDaemonConfig),
      // then every table and kernel (loadDaemonCalibrations), as the daemon's constructor does.
      const auto cfg = transport::loadDaemonConfig(*check, args.option("preset").value_or(""));
      (void)transport::loadDaemonCalibrations(cfg);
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
      // The override keeps the inputs' security: the CURVE settings of the first configured input
      // that has them. Dropping it takes --insecure-input, and is logged at WARNING.
      const transport::ZmqSourceConfig* secured = nullptr;
      for (const auto& c : opt.config.inputs)
        if (!secured && c.curve.enabled) secured = &c;
      if (secured && args.flag("insecure-input")) {
        transport::Logger(opt.config.logLevel, opt.config.logJson)
            .log(transport::LogLevel::kWarning, "insecure_input",
                 {{"endpoint", *in},
                  {"configured", secured->endpoint},
                  {"detail",
                   "--insecure-input: the --input socket accepts any sender, without the "
                   "configured CURVE"}});
      } else if (secured) {
        z.curve = secured->curve;
      }
      z.validate("--input");
      opt.config.inputs = {z};
    } else if (args.flag("insecure-input")) {
      throw cli::UsageError("--insecure-input only goes with --input");
    }
    if (auto out = args.option("output")) opt.config.publisher.endpoint = *out;
    if (auto m = args.option("metrics")) opt.config.metrics.address = *m;
    if (auto replay = args.option("replay")) {
      opt.replayFile = *replay;
      opt.replay.speed = transport::parseReplaySpeed(args.option("speed").value_or("max"));
      if (auto s = args.option("start")) opt.replay.start = transport::parseTimeBound(*s, "--start");
      if (auto s = args.option("stop")) opt.replay.stop = transport::parseTimeBound(*s, "--stop");
      opt.replay.validate();
      opt.inputPolicy.maxSkippedFraction =
          args.number("max-skipped-fraction", opt.inputPolicy.maxSkippedFraction);
      opt.inputPolicy.validate();
    } else if (opt.config.inputs.empty()) {
      throw cli::UsageError("no input: configure inputs { ... }, or give --input ENDPOINT or --replay FILE");
    }
    for (std::size_t i = 0; i < opt.config.inputs.size(); ++i) {
      const auto& in = opt.config.inputs[i];
      if (in.curve.enabled) {
        const auto pub = transport::curvePublicKey(in.curve.secretKey, "inputs[" + std::to_string(i) + "].curve");
        std::fprintf(stderr, "staffd: input %s: CURVE, server public key %s, %zu allowed client keys\n",
                     in.endpoint.c_str(), transport::z85(pub).c_str(), in.curve.allowed.size());
      }
    }
    if (const auto& out = opt.config.publisher.curve; out.enabled)
      std::fprintf(stderr, "staffd: output: CURVE, server public key %s, %zu allowed client keys\n",
                   transport::z85(transport::curvePublicKey(out.secretKey, "output.curve")).c_str(),
                   out.allowed.size());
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
    if (status != 0) {
      std::fprintf(stderr, "staffd: %s\n", daemon.failure().c_str());
      return status;
    }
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
