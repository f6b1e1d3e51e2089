// staff sim SCENARIO: the simulated stream of a scenario to a raw packet file (and a truth CSV),
// or live to a daemon at real-time pace times X (the live output is staff-net's: SimLive.cpp).
// Wiring only: the model is staff_simulation.
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <optional>
#include <string>

#include "common/Args.hpp"
#include "common/CsvWriter.hpp"
#include "common/ExecSibling.hpp"
#include "common/Json.hpp"
#include "common/SignalStop.hpp"
#include "config/DaemonConfig.hpp"
#include "config/ReplayOptions.hpp"
#include "simulation/StreamSimulator.hpp"
#include "staff/Commands.hpp"
#include "staff/ScenarioFile.hpp"
#include "staff/SimOutput.hpp"

namespace staff::cli {
namespace {

constexpr const char* kHelp =
    R"(usage: staff sim SCENARIO --out FILE.dwp [--truth TRUTH.csv] [options]
       staff sim SCENARIO --to ENDPOINT [--speed X|max] [--truth TRUTH.csv] [options]

Simulates the scenario (config/scenarios/*.textproto, schema proto/staff/v1/scenario.proto,
docs/simulation.md) through the forward model: field in GSE -> SR2 -> spinning sensors -> transfer
function -> ADC -> on-board delta encoder -> CCSDS packets, with sun-pulse and attitude packets, in
emission order. Packets lost in transit or dropped on board are not written.

  --out FILE.dwp     write a raw packet file (ICD 1)
  --to ENDPOINT      PUSH the packets to a daemon's PULL input (connect; --bind to bind instead)
  --speed X|max      live pace: X times real time (default 1), max: as fast as the receiver takes
  --truth CSV        the truth per sample (every sample taken, sent or not):
                     tt2000_ns,segment,rate,sent,{bx,by,bz}_gse_nt,{bx,by,bz}_gse_nodc_nt,
                     {bx,by,bz}_sr2_nt,{bx,by,bz}_sr2_nodc_nt,dcx_sr2_nt,dcy_sr2_nt,b_perp_nt,
                     dc_phase_deg,spin_phase_deg,{vx,vy,vz}_scs,flags,clipped
  --seed N           replaces the scenario's seed
  --noise-scale X    replaces sensor_noise.scale (0: no sensor noise)
  --config CFG       daemon configuration: APIDs and the spacecraft's frame chain (default: the
                     ICD defaults, as in config/staffd.textproto)
  --linger S         live: at the end, wait up to S seconds for unsent packets (default 10)
  --quiet            no progress lines

Progress goes to stderr about once a second and a JSON summary line at the end (packets by kind,
samples, dropped packets, seconds).
)";

using FilePtr = std::unique_ptr<std::FILE, int (*)(std::FILE*)>;

FilePtr openWrite(const std::string& path, const char* mode) {
  std::FILE* f = std::fopen(path.c_str(), mode);
  if (!f) throw std::runtime_error("cannot write " + path);
  return FilePtr(f, std::fclose);
}

void writeTruth(CsvWriter& csv, const simulation::TruthSample& t) {
  constexpr double kDeg = 180.0 / 3.14159265358979323846;
  csv.field(t.time)
      .field(static_cast<std::uint64_t>(t.segment))
      .field(core::bitRateName(t.rate))
      .field(t.sent ? 1 : 0);
  const Eigen::Vector3d gse = t.bGse.v, gseNoDc = t.bGse.v - t.dcGse.v, sr2 = t.bSr2.v,
                        sr2NoDc = t.bSr2.v - t.dcSr2.v;
  for (const Eigen::Vector3d* v : {&gse, &gseNoDc, &sr2, &sr2NoDc})
    for (int c = 0; c < 3; ++c) csv.field((*v)(c));
  csv.field(t.dcSr2.x())
      .field(t.dcSr2.y())
      .field(t.bPerpNt())
      .field(t.dcPhaseRad() * kDeg)
      .field(t.spinPhaseRad * kDeg);
  for (double v : t.voltsScs) csv.field(v);
  csv.field(static_cast<std::uint64_t>(t.flags)).field(static_cast<std::uint64_t>(t.clipped));
  csv.endRow();
}

// The raw packet file of --out.
class FileOutput final : public SimPacketOutput {
 public:
  explicit FileOutput(const std::string& path) : file_(openWrite(path, "wb")) {}
  bool put(const simulation::SimPacket& p) override {
    ok_ = ok_ && std::fwrite(p.bytes.data(), 1, p.bytes.size(), file_.get()) == p.bytes.size();
    return true;  // a write error is reported at the end, with the summary
  }
  bool finish() override { return std::fflush(file_.get()) == 0 && ok_; }

 private:
  FilePtr file_;
  bool ok_ = true;
};

// What the command line asks for, with the scenario it names (parseSimOptions).
struct SimOptions {
  std::string scenarioPath;
  std::optional<std::string> out, to;
  simulation::ScenarioSpec spec;
  simulation::StreamGeometry geometry;
  double speed = 1.0;
  double lingerS = 10.0;
};

// --config: the APIDs and the spacecraft's frame chain of a daemon configuration.
simulation::StreamGeometry geometryFromConfig(const std::string& cfgPath, int spacecraft) {
  simulation::StreamGeometry geometry;
  const auto cfg = transport::loadDaemonConfig(cfgPath);
  geometry.apids = cfg.apidMap;
  bool found = false;
  for (const auto& p : cfg.spacecraft)
    if (p.spacecraft == spacecraft) {
      geometry.chain = p.chain;
      found = true;
    }
  if (!found)
    throw UsageError("spacecraft " + std::to_string(spacecraft) + " is not configured in " +
                     cfgPath);
  return geometry;
}

SimOptions parseSimOptions(const Args& args) {
  if (args.positionals().size() != 1) throw UsageError("give exactly one SCENARIO file");
  SimOptions o;
  o.out = args.option("out");
  o.to = args.option("to");
  if (o.out.has_value() == o.to.has_value())
    throw UsageError("give either --out FILE or --to ENDPOINT");
  o.scenarioPath = args.positionals()[0];
  o.spec = loadScenario(o.scenarioPath);
  if (auto s = args.option("seed")) {
    try {
      o.spec.seed = std::stoull(*s);
    } catch (const std::exception&) {
      throw UsageError("--seed needs a non-negative integer");
    }
  }
  if (args.option("noise-scale")) o.spec.sensorNoise.scale = args.number("noise-scale", 1.0);
  if (auto cfgPath = args.option("config"))
    o.geometry = geometryFromConfig(*cfgPath, o.spec.spacecraft);
  if (auto s = args.option("speed")) o.speed = transport::parseReplaySpeed(*s);
  o.lingerS = args.number("linger", 10.0);
  if (!(o.lingerS >= 0.0) || !std::isfinite(o.lingerS))
    throw UsageError("--linger needs seconds >= 0");
  return o;
}

// --truth: the truth CSV with its header row, when asked for.
struct TruthOutput {
  FilePtr file{nullptr, std::fclose};
  std::unique_ptr<CsvWriter> csv;
  explicit TruthOutput(const std::optional<std::string>& path) {
    if (!path) return;
    file = openWrite(*path, "w");
    csv = std::make_unique<CsvWriter>(file.get());
    csv->raw(
        "tt2000_ns,segment,rate,sent,bx_gse_nt,by_gse_nt,bz_gse_nt,bx_gse_nodc_nt,by_gse_nodc_nt,"
        "bz_gse_nodc_nt,"
        "bx_sr2_nt,by_sr2_nt,bz_sr2_nt,bx_sr2_nodc_nt,by_sr2_nodc_nt,bz_sr2_nodc_nt,dcx_sr2_nt,dcy_"
        "sr2_nt,b_perp_nt,"
        "dc_phase_deg,spin_phase_deg,vx_scs,vy_scs,vz_scs,flags,clipped\n");
  }
};

// What the run wrote: packets by PacketKind value and bytes.
struct SimWritten {
  std::array<std::uint64_t, 1 + telemetry::kPacketKindCount> packets{};
  std::uint64_t bytes = 0;
};

// Runs the simulator to its end (or a stop signal, or an output that takes no more), with a
// progress line on stderr about once a second unless `quiet`.
SimWritten runSimulation(simulation::StreamSimulator& sim, SimPacketOutput& output,
                         CsvWriter* truth, bool quiet) {
  using Clock = std::chrono::steady_clock;
  auto lastProgress = Clock::now();
  SimWritten w;
  simulation::SimBatch batch;
  while (!stopRequested() && sim.next(batch)) {
    for (const simulation::SimPacket& p : batch.packets) {
      if (p.lost) continue;
      if (!output.put(p)) break;
      ++w.packets[static_cast<std::size_t>(p.kind)];
      w.bytes += p.bytes.size();
    }
    if (truth)
      for (const auto& t : batch.truth) writeTruth(*truth, t);
    batch.clear();
    const auto now = Clock::now();
    if (!quiet && now - lastProgress >= std::chrono::seconds(1)) {
      lastProgress = now;
      const auto& n = w.packets;
      std::fprintf(stderr, "staff sim: %5.1f%%  %llu samples  %llu packets\n",
                   100.0 * sim.fraction(), static_cast<unsigned long long>(sim.counters().samples),
                   static_cast<unsigned long long>(n[1] + n[2] + n[3] + n[4]));
    }
  }
  return w;
}

// The JSON summary line of the end (stderr).
std::string summaryText(const SimOptions& o, const simulation::StreamSimulator& sim,
                        const SimWritten& w, double seconds) {
  const auto& c = sim.counters();
  JsonObject packets;
  packets.add("science", w.packets[1])
      .add("sun_pulse", w.packets[2])
      .add("attitude", w.packets[3])
      .add("fgm", w.packets[4]);
  JsonObject dropped;
  dropped.add("science_lost", c.sciencePacketsLost)
      .add("attitude_lost", c.attitudePacketsLost)
      .add("sun_pulses_dropped", c.sunPulsesDropped);
  JsonObject summary;
  summary.add("scenario", o.spec.name.empty() ? o.scenarioPath : o.spec.name)
      .add("spacecraft", o.spec.spacecraft)
      .add("seed", static_cast<std::uint64_t>(o.spec.seed))
      .add(o.out ? "out" : "to", o.out ? *o.out : *o.to)
      .add("packets", packets)
      .add("dropped", dropped)
      .add("bytes", w.bytes)
      .add("samples", c.samples)
      .add("samples_sent", c.samples - c.samplesLost)
      .add("clipped_samples", c.clippedSamples)
      .add("slew_limited_samples", c.slewLimitedSamples)
      .add("segments", c.segments)
      .add("scenario_seconds", o.spec.durationS)
      .add("seconds", seconds)
      .add("complete", sim.done());
  return summary.str();
}

}  // namespace

int simCommand(int argc, char** argv, SimLiveOutputFactory live) {
  Args args(argc, argv, 2, {"help", "bind", "quiet"},
            {"out", "to", "speed", "truth", "seed", "noise-scale", "config", "linger"});
  if (args.flag("help")) {
    std::fputs(kHelp, stdout);
    return 0;
  }
  const SimOptions o = parseSimOptions(args);
  // The live output needs ZeroMQ, which `staff` does not link: staff-net runs it, same arguments.
  if (o.to && live == nullptr) return execSibling("staff-net", argv);

  simulation::StreamSimulator sim(o.spec, o.geometry);
  std::unique_ptr<SimPacketOutput> output;
  if (o.out)
    output = std::make_unique<FileOutput>(*o.out);
  else
    output = live(SimLiveOptions{*o.to, args.flag("bind"), o.speed, o.lingerS});
  TruthOutput truth(args.option("truth"));
  installStopSignals();

  const auto wall0 = std::chrono::steady_clock::now();
  const SimWritten written = runSimulation(sim, *output, truth.csv.get(), args.flag("quiet"));
  bool ok = true;
  if (truth.csv) ok = truth.csv->flush() && ok;
  ok = output->finish() && ok;
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  std::fprintf(stderr, "%s\n", summaryText(o, sim, written, seconds).c_str());
  if (!ok) {
    std::fprintf(stderr, "staff sim: write error\n");
    return 1;
  }
  return 0;
}

}  // namespace staff::cli
