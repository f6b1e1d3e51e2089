// staff sim SCENARIO: the simulated stream of a scenario to a raw packet file (and a truth CSV),
// or live to a daemon at real-time pace times X (the live output is staff-net's: SimLive.cpp).
// Wiring only: the model is staff_simulation.
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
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

}  // namespace

int simCommand(int argc, char** argv, SimLiveOutputFactory live) {
  Args args(argc, argv, 2, {"help", "bind", "quiet"},
            {"out", "to", "speed", "truth", "seed", "noise-scale", "config", "linger"});
  if (args.flag("help")) {
    std::fputs(kHelp, stdout);
    return 0;
  }
  if (args.positionals().size() != 1) throw UsageError("give exactly one SCENARIO file");
  const auto out = args.option("out");
  const auto to = args.option("to");
  if (out.has_value() == to.has_value())
    throw UsageError("give either --out FILE or --to ENDPOINT");
  const std::string scenarioPath = args.positionals()[0];
  simulation::ScenarioSpec spec = loadScenario(scenarioPath);
  if (auto s = args.option("seed")) {
    try {
      spec.seed = std::stoull(*s);
    } catch (const std::exception&) {
      throw UsageError("--seed needs a non-negative integer");
    }
  }
  if (args.option("noise-scale")) spec.sensorNoise.scale = args.number("noise-scale", 1.0);
  simulation::StreamGeometry geometry;
  if (auto cfgPath = args.option("config")) {
    const auto cfg = transport::loadDaemonConfig(*cfgPath);
    geometry.apids = cfg.apidMap;
    bool found = false;
    for (const auto& p : cfg.spacecraft)
      if (p.spacecraft == spec.spacecraft) {
        geometry.chain = p.chain;
        found = true;
      }
    if (!found)
      throw UsageError("spacecraft " + std::to_string(spec.spacecraft) + " is not configured in " +
                       *cfgPath);
  }
  double speed = 1.0;
  if (auto s = args.option("speed")) speed = transport::parseReplaySpeed(*s);
  const double lingerS = args.number("linger", 10.0);
  if (!(lingerS >= 0.0) || !std::isfinite(lingerS)) throw UsageError("--linger needs seconds >= 0");
  // The live output needs ZeroMQ, which `staff` does not link: staff-net runs it, same arguments.
  if (to && live == nullptr) return execSibling("staff-net", argv);

  simulation::StreamSimulator sim(spec, geometry);

  std::unique_ptr<SimPacketOutput> output;
  if (out)
    output = std::make_unique<FileOutput>(*out);
  else
    output = live(SimLiveOptions{*to, args.flag("bind"), speed, lingerS});
  FilePtr truthFile(nullptr, std::fclose);
  std::unique_ptr<CsvWriter> truth;
  if (auto t = args.option("truth")) {
    truthFile = openWrite(*t, "w");
    truth = std::make_unique<CsvWriter>(truthFile.get());
    truth->raw(
        "tt2000_ns,segment,rate,sent,bx_gse_nt,by_gse_nt,bz_gse_nt,bx_gse_nodc_nt,by_gse_nodc_nt,"
        "bz_gse_nodc_nt,"
        "bx_sr2_nt,by_sr2_nt,bz_sr2_nt,bx_sr2_nodc_nt,by_sr2_nodc_nt,bz_sr2_nodc_nt,dcx_sr2_nt,dcy_"
        "sr2_nt,b_perp_nt,"
        "dc_phase_deg,spin_phase_deg,vx_scs,vy_scs,vz_scs,flags,clipped\n");
  }
  installStopSignals();

  using Clock = std::chrono::steady_clock;
  const auto wall0 = Clock::now();
  auto lastProgress = wall0;
  std::array<std::uint64_t, 1 + telemetry::kPacketKindCount> written{};  // by PacketKind value
  std::uint64_t bytes = 0;
  bool ok = true;
  simulation::SimBatch batch;
  while (!stopRequested() && sim.next(batch)) {
    for (const simulation::SimPacket& p : batch.packets) {
      if (p.lost) continue;
      if (!output->put(p)) break;
      ++written[static_cast<std::size_t>(p.kind)];
      bytes += p.bytes.size();
    }
    if (truth)
      for (const auto& t : batch.truth) writeTruth(*truth, t);
    batch.clear();
    const auto now = Clock::now();
    if (!args.flag("quiet") && now - lastProgress >= std::chrono::seconds(1)) {
      lastProgress = now;
      std::fprintf(
          stderr, "staff sim: %5.1f%%  %llu samples  %llu packets\n", 100.0 * sim.fraction(),
          static_cast<unsigned long long>(sim.counters().samples),
          static_cast<unsigned long long>(written[1] + written[2] + written[3] + written[4]));
    }
  }
  if (truth) ok = truth->flush() && ok;
  ok = output->finish() && ok;
  const double seconds = std::chrono::duration<double>(Clock::now() - wall0).count();
  const auto& c = sim.counters();
  JsonObject packets;
  packets.add("science", written[1])
      .add("sun_pulse", written[2])
      .add("attitude", written[3])
      .add("fgm", written[4]);
  JsonObject dropped;
  dropped.add("science_lost", c.sciencePacketsLost)
      .add("attitude_lost", c.attitudePacketsLost)
      .add("sun_pulses_dropped", c.sunPulsesDropped);
  JsonObject summary;
  summary.add("scenario", spec.name.empty() ? scenarioPath : spec.name)
      .add("spacecraft", spec.spacecraft)
      .add("seed", static_cast<std::uint64_t>(spec.seed))
      .add(out ? "out" : "to", out ? *out : *to)
      .add("packets", packets)
      .add("dropped", dropped)
      .add("bytes", bytes)
      .add("samples", c.samples)
      .add("samples_sent", c.samples - c.samplesLost)
      .add("clipped_samples", c.clippedSamples)
      .add("slew_limited_samples", c.slewLimitedSamples)
      .add("segments", c.segments)
      .add("scenario_seconds", spec.durationS)
      .add("seconds", seconds)
      .add("complete", sim.done());
  std::fprintf(stderr, "%s\n", summary.str().c_str());
  if (!ok) {
    std::fprintf(stderr, "staff sim: write error\n");
    return 1;
  }
  return 0;
}

}  // namespace staff::cli
