// staffd: the STAFF-SC streaming calibration daemon (docs/operations.md). Wiring only.
#include <atomic>
#include <chrono>
#include <cstdio>
#include <exception>
#include <optional>
#include <string>
#include <thread>

#include "calibration/KernelDesign.hpp"
#include "common/Args.hpp"
#include "common/BuildVersion.hpp"
#include "common/DefaultConfig.hpp"
#include "common/SignalStop.hpp"
#include "config/DaemonCalibrations.hpp"
#include "config/DaemonConfig.hpp"
#include "core/Error.hpp"
#include "daemon/Daemon.hpp"
#include "net/CurveKeys.hpp"
#include "ops/Log.hpp"

namespace {

constexpr const char* kHelp = R"(usage: staffd [--config FILE] [options]
       staffd --check-config FILE
       staffd --replay FILE [--speed X|max] [--start T] [--stop T] [--config FILE]

The STAFF-SC streaming calibration daemon: raw CCSDS packets in (ZeroMQ PULL/SUB, one packet per
message), calibrated SR2/GSE waveforms, spin-plane DC field, spectra, events and status out
(one ZeroMQ XPUB socket, messages [topic][protobuf]), Prometheus metrics on /metrics with
/healthz and /readyz.

  --config FILE         configuration (text-format proto/staff/v1/config.proto); default
                        /etc/staff/staffd.textproto when installed, the source tree's
                        config/staffd.textproto when run from the build directory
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
  --control ENDPOINT    override control.endpoint: the socket of `staff control` (replay: pause,
                        resume, seek, speed, status; live: status)
  --metrics HOST:PORT   override metrics.address (port 0: ephemeral)
  --no-metrics          no HTTP endpoint (/metrics, /healthz, /readyz)
                        With --replay, output.endpoint and metrics.address that neither the
                        configuration file nor the command line sets take free loopback ports
                        (printed), so that a replay runs beside a live daemon.
  --preset caa|themis|staff  override calibration.preset
  --version             print the version and the git commit
  -h, --help            this help

SIGINT/SIGTERM: stop ingest, flush every pipeline (edge outputs), publish, exit 0 (a replay
stopped before its file held a packet: 1).
SIGHUP: re-read and validate the configuration and its tables; a changed calibration applies from
each spacecraft's next segment start; an invalid file is logged and the old one kept.
)";

}  // namespace

// With logging.json, staffd's own lines (start, signal, stop, CURVE keys, errors after the
// configuration was read) are JSON lines like the daemon's log, so that stderr holds only JSON
// (issue 16 item 7); without it they are the plain `staffd: ...` lines.
namespace {
std::optional<staff::transport::Logger> jsonLog;

void say(staff::transport::LogLevel level, const std::string& event, const std::string& plain,
         const staff::transport::Logger::Fields& fields) {
  if (jsonLog)
    jsonLog->log(level, event, fields);
  else
    std::fprintf(stderr, "staffd: %s\n", plain.c_str());
}
}  // namespace

namespace {

using namespace staff;

// --check-config FILE: the start's own checks: the file, every section, the journal directory
// (loadDaemonConfig), then every table and kernel (loadDaemonCalibrations), as the daemon's
// constructor does.
int checkConfig(const cli::Args& args, const std::string& check) {
  const auto cfg = transport::loadDaemonConfig(check, args.option("preset").value_or(""));
  (void)transport::loadDaemonCalibrations(cfg);
  std::fputs(transport::effectiveConfigText(cfg).c_str(), stdout);
  std::fprintf(stderr, "staffd: %s is valid\n", check.c_str());
  return 0;
}

// --input ENDPOINT replaces the configured inputs by one bound PULL socket.
void applyInputOverride(const cli::Args& args, transport::DaemonOptions& opt) {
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
}

// The replay's ports that nobody configured (taken free on loopback, said once bound).
struct FreePorts {
  bool output = false, metrics = false;
};

// --output, --control, --metrics, --no-metrics; with --replay, the free ports.
FreePorts applySocketOverrides(const cli::Args& args, transport::DaemonOptions& opt) {
  // A replay beside a live daemon: the ports nobody configured are free ones, said below.
  const bool replayMode = args.option("replay").has_value();
  FreePorts free;
  free.output = replayMode && !args.option("output") && !opt.config.outputEndpointSet;
  free.metrics = replayMode && !args.option("metrics") && !opt.config.metricsAddressSet &&
                 !args.flag("no-metrics");
  if (free.output) opt.config.publisher.endpoint = "tcp://127.0.0.1:*";
  if (free.metrics) opt.config.metrics.address = "127.0.0.1:0";
  if (auto out = args.option("output")) opt.config.publisher.endpoint = *out;
  if (auto c = args.option("control")) {
    opt.config.control.endpoint = *c;  // keeps control.curve when the file sets it
    opt.config.control.validate();
  }
  if (auto m = args.option("metrics")) opt.config.metrics.address = *m;
  if (args.flag("no-metrics")) {
    if (args.option("metrics"))
      throw cli::UsageError("--no-metrics and --metrics exclude each other");
    opt.config.metrics.http = transport::HttpEndpoint::kNone;
  }
  return free;
}

// --replay FILE with --speed, --start, --stop, --max-skipped-fraction; without it, an input.
void applyReplayOptions(const cli::Args& args, transport::DaemonOptions& opt) {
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
    throw cli::UsageError(
        "no input: configure inputs { ... }, or give --input ENDPOINT or --replay FILE");
  }
}

// The daemon's options: the configuration file and the command line's overrides.
transport::DaemonOptions daemonOptions(const cli::Args& args, FreePorts& free) {
  transport::DaemonOptions opt;
  opt.version = cli::versionWithCommit();
  const auto configPath = args.option("config");
  const std::string configFile = configPath ? *configPath : cli::defaultConfigPath();
  const std::string preset = args.option("preset").value_or("");
  opt.config = transport::loadDaemonConfig(configFile, preset);
  // SIGHUP: the same file with the same --preset (the command line's socket overrides stay: a
  // reload changes only the calibration, docs/operations.md "Reload").
  opt.reloadConfig = [configFile, preset] {
    return transport::loadDaemonConfig(configFile, preset);
  };
  if (opt.config.logJson) jsonLog.emplace(opt.config.logLevel, true);
  applyInputOverride(args, opt);
  free = applySocketOverrides(args, opt);
  applyReplayOptions(args, opt);
  return opt;
}

// The CURVE server public keys of the inputs and the output, logged at the start.
void sayCurveKeys(const transport::DaemonConfig& config) {
  for (std::size_t i = 0; i < config.inputs.size(); ++i) {
    const auto& in = config.inputs[i];
    if (in.curve.enabled) {
      const auto pub = transport::z85(
          transport::curvePublicKey(in.curve.secretKey, "inputs[" + std::to_string(i) + "].curve"));
      say(transport::LogLevel::kInfo, "curve_input",
          "input " + in.endpoint + ": CURVE, server public key " + pub + ", " +
              std::to_string(in.curve.allowed.size()) + " allowed client keys",
          {{"endpoint", in.endpoint},
           {"server_public_key", pub},
           {"allowed_client_keys", in.curve.allowed.size()}});
    }
  }
  if (const auto& out = config.publisher.curve; out.enabled) {
    const auto pub = transport::z85(transport::curvePublicKey(out.secretKey, "output.curve"));
    say(transport::LogLevel::kInfo, "curve_output",
        "output: CURVE, server public key " + pub + ", " + std::to_string(out.allowed.size()) +
            " allowed client keys",
        {{"server_public_key", pub}, {"allowed_client_keys", out.allowed.size()}});
  }
}

// The sockets bound (and, for a replay, which of them took free ports).
void sayBound(transport::Daemon& daemon, const FreePorts& free, bool metricsOff) {
  if (free.output || free.metrics) {
    const std::string which = std::string(free.output ? "output.endpoint" : "") +
                              (free.output && free.metrics ? " and " : "") +
                              (free.metrics ? "metrics.address" : "");
    say(transport::LogLevel::kInfo, "replay_free_ports",
        "replay: " + which + " not configured: on free loopback port" +
            (free.output && free.metrics ? "s" : "") + " (below), beside any live daemon",
        {{"not_configured", which}});
  }
  std::string inputs;
  for (const auto& e : daemon.inputEndpoints()) inputs += (inputs.empty() ? "" : " ") + e;
  const std::string metricsWhere = metricsOff
                                       ? std::string("metrics off")
                                       : "metrics on port " + std::to_string(daemon.metricsPort());
  const std::string control = daemon.controlEndpoint();
  say(transport::LogLevel::kInfo, "bound",
      "run " + daemon.runId() + ", publishing on " + daemon.outputEndpoint() + ", " + metricsWhere +
          ", inputs: " + inputs + (control.empty() ? std::string() : ", control on " + control),
      {{"run_id", daemon.runId()},
       {"output", daemon.outputEndpoint()},
       {"metrics_port", metricsOff ? std::uint16_t{0} : daemon.metricsPort()},
       {"inputs", inputs},
       {"control", control}});
}

// Runs the daemon to its end, with a watcher thread that turns SIGINT/SIGTERM into stop() and
// SIGHUP into reload(). Returns the daemon's exit status, said on stderr.
int runDaemon(transport::Daemon& daemon) {
  int status = 0;
  std::thread runner([&] { status = daemon.run(); });
  std::atomic<bool> finished{false};
  std::thread watcher([&] {
    while (!finished.load()) {
      if (cli::stopRequested()) {
        say(transport::LogLevel::kInfo, "signal",
            "signal " + std::to_string(cli::stopSignal()) + ": stopping ingest, flushing pipelines",
            {{"signal", cli::stopSignal()}, {"detail", "stopping ingest, flushing pipelines"}});
        daemon.stop();
        break;
      }
      if (cli::takeReloadRequest()) {
        say(transport::LogLevel::kInfo, "signal", "signal 1 (SIGHUP): reloading the configuration",
            {{"signal", 1}, {"detail", "reloading the configuration"}});
        daemon.reload();
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
  });
  runner.join();
  finished.store(true);
  watcher.join();
  if (status != 0) {
    say(transport::LogLevel::kError, "failed", daemon.failure(),
        {{"error", daemon.failure()}, {"exit", status}});
    return status;
  }
  say(transport::LogLevel::kInfo, "stopped", "stopped cleanly", {{"detail", "stopped cleanly"}});
  return status;
}

// Everything but the exceptions' exit statuses (main).
int staffd(int argc, char** argv) {
  if (argc > 1 && std::string(argv[1]) == "-h") {
    std::fputs(kHelp, stdout);
    return 0;
  }
  cli::Args args(argc, argv, 1, {"help", "version", "insecure-input", "no-metrics"},
                 {"config", "check-config", "replay", "speed", "start", "stop", "input", "output",
                  "metrics", "preset", "max-skipped-fraction", "control"});
  if (args.flag("help")) {
    std::fputs(kHelp, stdout);
    return 0;
  }
  if (args.flag("version")) {
    std::printf("%s\n", cli::versionLine("staffd").c_str());
    return 0;
  }
  if (!args.positionals().empty())
    throw cli::UsageError("unexpected argument '" + args.positionals()[0] + "'");
  // Least-squares kernel designs kept beside the FFTW wisdom: a second start designs nothing.
  calibration::setKernelCache(
      {calibration::defaultKernelCacheDirectory(),
       [](const std::string& m) { std::fprintf(stderr, "staffd: warning: %s\n", m.c_str()); }});
  if (auto check = args.option("check-config")) return checkConfig(args, *check);
  FreePorts free;
  transport::DaemonOptions opt = daemonOptions(args, free);
  sayCurveKeys(opt.config);
  const bool metricsOff = opt.config.metrics.http == transport::HttpEndpoint::kNone;
  transport::Daemon daemon(std::move(opt));
  cli::installStopSignals();
  cli::installReloadSignal();
  sayBound(daemon, free, metricsOff);
  return runDaemon(daemon);
}

}  // namespace

int main(int argc, char** argv) {
  using namespace staff;
  try {
    return staffd(argc, argv);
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
    say(transport::LogLevel::kError, "failed", e.what(), {{"error", e.what()}, {"exit", 1}});
    return 1;
  }
}
