// staff calibrate: a raw packet file (or a CSV of volts) through the same pipeline as staffd, to CSV.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <numbers>
#include <sstream>

#include "calibration/TransferFunctionSet.hpp"
#include "common/Args.hpp"
#include "common/CsvWriter.hpp"
#include "common/Json.hpp"
#include "common/Progress.hpp"
#include "frames/FrameChain.hpp"
#include "pipeline/SpacecraftPipeline.hpp"
#include "staff/Commands.hpp"
#include "telemetry/RawFileReader.hpp"
#include "telemetry/TelemetryFrontEnd.hpp"
#include "transport/DaemonConfig.hpp"

namespace staff::cli {
namespace {

constexpr const char* kHelp = R"(usage: staff calibrate FILE --config CFG [options]
       staff calibrate FILE --volts-csv --rate-hz FS --tables PREFIX [options]

Calibrates a raw packet file (ICD 1) through the same pipeline as staffd and writes CSV rows
  tt2000_ns,bx_nt,by_nt,bz_nt,quality
one per input sample (quality: bit set of docs/calibration.md).

  --config CFG            daemon configuration (config/staffd.textproto): APIDs, tables,
                          calibration parameters, frames
  --preset caa|themis|staff  calibration preset (overrides the configuration's)
  --frame scs|dss|sr2|isr2|gse  output frame (default dss); scs: the sensor axes x, y, z as the
                          transfer functions are (no permutation to DSS: THEMIS/SPEDAS use)
  --with-dc               add the spin-plane DC field back (paper step 5; sr2, isr2, gse)
  --dc-out DC.csv         spin-plane DC field per sample:
                          tt2000_ns,bx_sr2_nt,by_sr2_nt,b_perp_nt,phase_deg,theta_deg
  --out OUT.csv           output file (default stdout)
  --sc N                  spacecraft to calibrate when the file holds several
  --quiet                 no progress on stderr

Volts input (--volts-csv): FILE is a CSV t_s,x_v,y_v,z_v in SCS sampled at --rate-hz, with
transfer functions PREFIX_x.csv, PREFIX_y.csv, PREFIX_z.csv. The spin fit and despin need
--spin-period-s and --spin-phase0-deg (phase of SRS X at t = 0); without them the fit is off
and only --frame dss or scs is possible. --nkern, --nshift, --f-cut-hz override the preset
(default caa).
)";

enum class OutFrame { kScs, kDss, kSr2, kIsr2, kGse };

OutFrame parseFrame(const std::string& s) {
  if (s == "scs") return OutFrame::kScs;
  if (s == "dss") return OutFrame::kDss;
  if (s == "sr2") return OutFrame::kSr2;
  if (s == "isr2") return OutFrame::kIsr2;
  if (s == "gse") return OutFrame::kGse;
  throw UsageError("--frame must be scs, dss, sr2, isr2 or gse, got '" + s + "'");
}

struct Writer {
  OutFrame frame;
  bool withDc;
  CsvWriter* out;
  CsvWriter* dc;
  std::uint64_t rows = 0;

  void write(const pipeline::PipelineOutput& po) {
    for (const pipeline::CalibratedSample& s : po.samples) {
      Eigen::Vector3d b = Eigen::Vector3d::Zero();
      const Eigen::Vector3d dcSr2 = s.dcSr2.v;
      switch (frame) {
        case OutFrame::kScs: b = s.bScs.v; break;
        case OutFrame::kDss: b = s.bDss.v; break;
        case OutFrame::kSr2: b = s.bSr2.v + (withDc ? dcSr2 : Eigen::Vector3d::Zero()); break;
        case OutFrame::kIsr2: {
          const Eigen::Vector3d v = s.bSr2.v + (withDc ? dcSr2 : Eigen::Vector3d::Zero());
          b = frames::FrameChain::sr2ToIsr2().matrix() * v;
          break;
        }
        case OutFrame::kGse: {
          b = s.bGse.v + (withDc ? s.dcGse.v : Eigen::Vector3d::Zero());
          break;
        }
      }
      out->field(s.time).field(b.x()).field(b.y()).field(b.z()).field(static_cast<std::uint64_t>(s.flags));
      out->endRow();
      if (dc) {
        dc->field(s.time).field(s.dcSr2.x()).field(s.dcSr2.y()).field(s.bPerpNt())
            .field(s.dcPhaseRad() * 180.0 / std::numbers::pi).field(s.thetaRad * 180.0 / std::numbers::pi);
        dc->endRow();
      }
      ++rows;
    }
  }
};

std::unique_ptr<std::FILE, int (*)(std::FILE*)> openOut(const std::optional<std::string>& path) {
  if (!path) return {stdout, [](std::FILE*) { return 0; }};
  std::FILE* f = std::fopen(path->c_str(), "w");
  if (!f) throw std::runtime_error("cannot write " + *path);
  return {f, std::fclose};
}

pipeline::RateCalibrations calibrationsFromConfig(const transport::DaemonConfig& cfg, int sc) {
  const auto set = calibration::TransferFunctionSet::load(cfg.transferFunctions, {sc});
  pipeline::RateCalibrations r;
  r.nbr = std::make_shared<const calibration::Calibration>(cfg.nbr, 25.0, set.get(sc, core::BitRate::kNbr));
  r.hbr = std::make_shared<const calibration::Calibration>(cfg.hbr, 450.0, set.get(sc, core::BitRate::kHbr));
  return r;
}

int calibratePackets(const Args& args, const std::string& file) {
  const auto cfg = transport::loadDaemonConfig(args.require("config"), args.option("preset").value_or(""));
  const OutFrame frame = parseFrame(args.option("frame").value_or("dss"));
  std::ifstream in(file, std::ios::binary);
  if (!in) {
    std::fprintf(stderr, "staff calibrate: cannot open %s\n", file.c_str());
    return 1;
  }
  const auto size = std::filesystem::file_size(file);
  telemetry::RawFileReader reader(in);
  telemetry::TelemetryFrontEnd frontEnd(cfg.apidMap, cfg.tracker);
  std::optional<int> sc;
  if (auto s = args.option("sc")) sc = std::stoi(*s);
  std::unique_ptr<pipeline::SpacecraftPipeline> pipe;
  auto outFile = openOut(args.option("out"));
  CsvWriter out(outFile.get());
  out.raw("tt2000_ns,bx_nt,by_nt,bz_nt,quality\n");
  auto dcFile = args.option("dc-out") ? openOut(args.option("dc-out")) : decltype(openOut({}))(nullptr, std::fclose);
  std::unique_ptr<CsvWriter> dc;
  if (dcFile) {
    dc = std::make_unique<CsvWriter>(dcFile.get());
    dc->raw("tt2000_ns,bx_sr2_nt,by_sr2_nt,b_perp_nt,phase_deg,theta_deg\n");
  }
  Writer w{frame, args.flag("with-dc"), &out, dc.get()};
  Progress progress("staff calibrate", !args.flag("quiet"));
  std::vector<telemetry::FrontEndItem> items;
  pipeline::PipelineOutput po;
  std::uint64_t otherSpacecraft = 0;
  auto feed = [&](const std::vector<telemetry::FrontEndItem>& released) {
    for (const auto& item : released) {
      const int itemSc = std::visit([](const auto& x) -> int {
        if constexpr (std::is_same_v<std::decay_t<decltype(x)>, telemetry::TrackedScience>) return x.packet.spacecraft;
        else return x.spacecraft;
      }, item);
      if (!sc) sc = itemSc;
      if (itemSc != *sc) {
        ++otherSpacecraft;
        continue;
      }
      if (!pipe) {
        const pipeline::PipelineConfig* pc = nullptr;
        for (const auto& p : cfg.spacecraft) {
          if (p.spacecraft == *sc) pc = &p;
        }
        if (!pc) throw std::runtime_error("spacecraft " + std::to_string(*sc) + " is not in " + cfg.path);
        pipe = std::make_unique<pipeline::SpacecraftPipeline>(*pc, calibrationsFromConfig(cfg, *sc));
      }
      po.clear();
      pipe->push(item, po);
      w.write(po);
    }
  };
  std::span<const std::uint8_t> packet;
  std::uint64_t offset = 0;
  while (reader.next(packet, offset)) {
    items.clear();
    frontEnd.push(packet, items);
    feed(items);
    progress.update(static_cast<double>(offset) / static_cast<double>(std::max<std::uintmax_t>(size, 1)), w.rows);
  }
  items.clear();
  frontEnd.flush(items);
  feed(items);
  if (pipe) {
    po.clear();
    pipe->flush(po);
    w.write(po);
  }
  progress.done(w.rows);
  const bool ok = out.flush() && (!dc || dc->flush());
  const auto& c = frontEnd.counters();
  JsonObject summary;
  summary.add("file", file)
      .add("spacecraft", sc.value_or(0))
      .add("packets", c.packets)
      .add("rejected", c.rejectedTotal())
      .add("segments", c.segments)
      .add("missing_samples", c.missingSamples)
      .add("samples_in", pipe ? pipe->samplesIn() : 0)
      .add("samples_out", w.rows)
      .add("other_spacecraft_items_ignored", otherSpacecraft)
      .add("skipped_bytes", reader.stats().skippedBytes);
  std::fprintf(stderr, "%s\n", summary.str().c_str());
  return ok && !reader.inputError() ? 0 : 1;
}

// --volts-csv: t_s,x_v,y_v,z_v rows.
int calibrateVolts(const Args& args, const std::string& file) {
  const double rateHz = args.number("rate-hz", 0.0);
  if (!(rateHz >= 1.0) || std::floor(rateHz) != rateHz) throw UsageError("--rate-hz must be a whole number of Hz >= 1");
  const auto fs = static_cast<std::int64_t>(rateHz);
  const std::string prefix = args.require("tables");
  const OutFrame frame = parseFrame(args.option("frame").value_or("dss"));
  const bool spin = args.option("spin-period-s").has_value();
  if (spin != args.option("spin-phase0-deg").has_value())
    throw UsageError("--spin-period-s and --spin-phase0-deg go together");
  if (!spin && frame != OutFrame::kDss && frame != OutFrame::kScs)
    throw UsageError("--frame other than dss or scs needs --spin-period-s and --spin-phase0-deg");
  const auto core = core::BitRate::kNbr;  // calibration key only: the clock runs at --rate-hz
  calibration::CalibrationParams p =
      calibration::CalibrationParams::preset(args.option("preset").value_or("caa"), fs >= 450 ? core::BitRate::kHbr : core);
  if (auto v = args.option("nkern")) p.nkern = std::stoi(*v);
  if (auto v = args.option("nshift")) p.nshift = std::stoi(*v);
  if (auto v = args.option("f-cut-hz")) p.fCutHz = std::stod(*v);
  if (!spin && p.fit == calibration::FitModel::kSpinTone) {  // no spin tone to fit, nor to track
    p.fit = calibration::FitModel::kMean;
    p.toneTracking = calibration::ToneTracking::kOff;
    p.toneChangeFlagNt = 0.0;
  }
  std::array<calibration::TransferFunction, 3> tfs{calibration::TransferFunction::load(prefix + "_x.csv"),
                                                   calibration::TransferFunction::load(prefix + "_y.csv"),
                                                   calibration::TransferFunction::load(prefix + "_z.csv")};
  auto cal = std::make_shared<const calibration::Calibration>(p, rateHz, tfs);
  pipeline::PipelineConfig pc;
  pipeline::SpacecraftPipeline pipe(pc, pipeline::RateCalibrations{cal, cal});
  std::ifstream in(file);
  if (!in) {
    std::fprintf(stderr, "staff calibrate: cannot open %s\n", file.c_str());
    return 1;
  }
  auto outFile = openOut(args.option("out"));
  CsvWriter out(outFile.get());
  out.raw("tt2000_ns,bx_nt,by_nt,bz_nt,quality\n");
  auto dcFile = args.option("dc-out") ? openOut(args.option("dc-out")) : decltype(openOut({}))(nullptr, std::fclose);
  std::unique_ptr<CsvWriter> dc;
  if (dcFile) {
    dc = std::make_unique<CsvWriter>(dcFile.get());
    dc->raw("tt2000_ns,bx_sr2_nt,by_sr2_nt,b_perp_nt,phase_deg,theta_deg\n");
  }
  Writer w{frame, args.flag("with-dc"), &out, dc.get()};
  std::vector<std::array<double, 3>> volts;
  std::vector<double> times;
  std::string line;
  int lineNo = 0;
  while (std::getline(in, line)) {
    ++lineNo;
    if (line.empty() || line[0] == '#' || (lineNo == 1 && line.rfind("t_s", 0) == 0)) continue;
    std::stringstream ss(line);
    std::string a, b, c, d;
    if (!std::getline(ss, a, ',') || !std::getline(ss, b, ',') || !std::getline(ss, c, ',') || !std::getline(ss, d, ','))
      throw std::runtime_error(file + ":" + std::to_string(lineNo) + ": expected t_s,x_v,y_v,z_v");
    times.push_back(std::stod(a));
    volts.push_back({std::stod(b), std::stod(c), std::stod(d)});
  }
  pipeline::PipelineOutput po;
  if (!times.empty()) {
    const core::Tt2000Ns t0 = static_cast<core::Tt2000Ns>(std::llround(times.front() * 1e9));
    if (spin) {
      // Sun pulses where phi = 0 (phi0 of the default chain): phi(t) = phase0 + 2 pi (t - t_first) / T.
      const double period = args.number("spin-period-s", 0.0);
      const double phase0 = args.number("spin-phase0-deg", 0.0) / 360.0;
      if (!(period > 0.0)) throw UsageError("--spin-period-s must be > 0");
      const double span = times.back() - times.front();
      for (double turn = std::floor(phase0) - 1; ; turn += 1.0) {
        const double t = (turn + 1.0 - phase0) * period;  // phase reaches a whole turn
        if (t > span + period) break;
        pipe.addSunPulse(t0 + static_cast<std::int64_t>(std::llround(t * 1e9)), period, po);
      }
    }
    // Consecutive runs whose times follow t0 + k / fs (within 1/4 sample) form one segment.
    std::size_t start = 0;
    const std::vector<core::QualityFlags> noFlags(volts.size(), 0);
    for (std::size_t i = 1; i <= times.size(); ++i) {
      const bool breakHere = i == times.size() ||
                             std::abs((times[i] - times[start]) * rateHz - static_cast<double>(i - start)) > 0.25;
      if (!breakHere) continue;
      const core::SampleClock clock(static_cast<core::Tt2000Ns>(std::llround(times[start] * 1e9)), fs);
      pipe.pushVolts(core, true, clock, std::span(volts).subspan(start, i - start),
                     std::span(noFlags).subspan(start, i - start), po);
      w.write(po);
      po.clear();
      start = i;
    }
  }
  pipe.flush(po);
  w.write(po);
  const bool ok = out.flush() && (!dc || dc->flush());
  std::fprintf(stderr, "{\"file\":\"%s\",\"samples_in\":%zu,\"samples_out\":%llu}\n", file.c_str(), volts.size(),
               static_cast<unsigned long long>(w.rows));
  return ok ? 0 : 1;
}

}  // namespace

int calibrateCommand(int argc, char** argv) {
  Args args(argc, argv, 2, {"help", "with-dc", "volts-csv", "quiet"},
            {"config", "preset", "frame", "dc-out", "out", "sc", "rate-hz", "tables", "spin-period-s",
             "spin-phase0-deg", "nkern", "nshift", "f-cut-hz"});
  if (args.flag("help")) {
    std::fputs(kHelp, stdout);
    return 0;
  }
  if (args.positionals().size() != 1) throw UsageError("give exactly one FILE");
  const std::string file = args.positionals()[0];
  return args.flag("volts-csv") ? calibrateVolts(args, file) : calibratePackets(args, file);
}

}  // namespace staff::cli
