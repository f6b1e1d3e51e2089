// staff monitors FILE --config CFG: the science monitors (MonitorStage: STAFF-FGM
// cross-calibration, SVD polarisation, noise floor) on a raw packet file that carries FGM vector
// packets (ICD 10) with the science, through the same front end and spacecraft pipeline as `staff
// calibrate`, with the configuration's monitor settings (staffd.monitors).
#include <cstdio>
#include <fstream>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <variant>

#include "calibration/TransferFunctionSet.hpp"
#include "common/Args.hpp"
#include "common/CsvWriter.hpp"
#include "common/Json.hpp"
#include "config/DaemonConfig.hpp"
#include "monitors/MonitorStage.hpp"
#include "pipeline/SpacecraftPipeline.hpp"
#include "staff/Commands.hpp"
#include "staff/MonitorsNetcdf.hpp"
#include "staff/TelemetryOptions.hpp"
#include "telemetry/RawFileReader.hpp"

namespace staff::cli {
namespace {

constexpr const char* kHelp =
    R"(usage: staff monitors FILE --config CFG [--sc N] [--dc-csv PATH] [--bands-csv PATH]
                      [--waves-csv PATH] [--noise-csv PATH] [--out X.nc]
                      [--max-skipped-fraction F] [--allow-cut-ends]

Runs the science monitors (docs/science-monitors.md) on a raw packet file with STAFF science and
FGM vector packets (ICD 10, e.g. from `staff sim` with an fgm section): the spin-plane DC field
against FGM (paper 9.3.1) with its running statistics (1 h and 24 h), the waveform comparison in
the 1 Hz and 6 Hz bands (paper 9.3.3-9.3.4), and the SVD polarisation per time-frequency cell
(Santolik et al. 2003; B0 from FGM), and the noise floor of the SR2 PSD against the sensitivity
curve (paper Sect. 4: excess per band, narrow lines). The JSON summary (statistics, counts by
verdict, noise intervals flagged and the lines found) goes to stdout. The monitors' settings are the
configuration's `monitors` section (docs/science-monitors.md, "Configuration"); a monitor switched
off there produces nothing here either.

  --config CFG       daemon configuration: APIDs (FGM kind FGM), tables, frame chain, calibration,
                     monitors
  --sc N             spacecraft to monitor (default: the first item's)
  --dc-csv PATH      one row per STAFF DC estimate compared:
                       tt2000_ns,verdict,fgm_vectors,staff_bperp_nt,fgm_bperp_nt,ratio,
                       staff_phase_deg,fgm_phase_deg,phase_difference_deg
  --bands-csv PATH   one row per waveform interval and band:
                       start_tt2000_ns,end_tt2000_ns,band,verdict,bins,amplitude_ratio,phase_deg,
                       coherence,staff_psd_nt2_per_hz,fgm_psd_nt2_per_hz
  --waves-csv PATH   one row per analysed frequency bin of each cell (trace above the threshold):
                       start_tt2000_ns,end_tt2000_ns,frequency_hz,psd_trace_nt2_per_hz,planarity,
                       ellipticity,sense,theta_kb_deg,phi_deg
  --noise-csv PATH   one row per noise interval and band, and one per spectral line:
                       start_tt2000_ns,end_tt2000_ns,rate,kind,low_hz,high_hz,ratio_x,ratio_y,
                       ratio_z,flags,line_frequency_hz,line_peak_ratio
                     (kind "band": the band's median PSD / curve per component and its flag bits:
                     excess x y z 1 2 4, increase x y z 8 16 32; kind "line": one line)
  --out X.nc         every result as a netCDF-4 file (docs/science-monitors.md, "Batch netCDF"):
                     DC estimates, band comparisons, polarisation cells with every bin's PSD trace
                     (the quicklook's Fig. 16 panels: staff_quicklook --waves-from X.nc), noise
                     intervals and lines
)";

using FilePtr = std::unique_ptr<std::FILE, int (*)(std::FILE*)>;

struct CsvFile {
  FilePtr file{nullptr, &std::fclose};
  std::unique_ptr<CsvWriter> csv;
  CsvFile(const std::optional<std::string>& path, const char* header) {
    if (!path) return;
    file.reset(std::fopen(path->c_str(), "w"));
    if (!file) throw std::runtime_error("cannot write " + *path);
    csv = std::make_unique<CsvWriter>(file.get());
    csv->raw(header);
  }
  bool close() { return !csv || (csv->flush() && std::fflush(file.get()) == 0); }
};

JsonObject statistics(const monitors::XcalStatistics& s) {
  JsonObject o;
  o.add("window_s", s.windowS)
      .add("ratio_mean", s.ratio.mean)
      .add("ratio_sigma", s.ratio.sigma)
      .add("ratio_count", s.ratio.count)
      .add("phase_mean_deg", s.phaseDeg.mean)
      .add("phase_sigma_deg", s.phaseDeg.sigma);
  return o;
}

// The four CSV outputs (each only when asked for), opened in this order.
struct MonitorsCsvs {
  CsvFile dc, bands, waves, noise;
  explicit MonitorsCsvs(const Args& args)
      : dc(args.option("dc-csv"),
           "tt2000_ns,verdict,fgm_vectors,staff_bperp_nt,fgm_bperp_nt,ratio,staff_phase_deg,"
           "fgm_phase_deg,phase_difference_deg\n"),
        bands(args.option("bands-csv"),
              "start_tt2000_ns,end_tt2000_ns,band,verdict,bins,amplitude_ratio,phase_deg,"
              "coherence,staff_psd_nt2_per_hz,fgm_psd_nt2_per_hz\n"),
        waves(args.option("waves-csv"),
              "start_tt2000_ns,end_tt2000_ns,frequency_hz,psd_trace_nt2_per_hz,planarity,"
              "ellipticity,sense,theta_kb_deg,phi_deg\n"),
        noise(args.option("noise-csv"),
              "start_tt2000_ns,end_tt2000_ns,rate,kind,low_hz,high_hz,ratio_x,ratio_y,ratio_z,"
              "flags,line_frequency_hz,line_peak_ratio\n") {}
  void write(const monitors::MonitorStageOutput& mo);
  bool close() { return dc.close() && bands.close() && waves.close() && noise.close(); }
};

void writeDcRows(CsvWriter& csv, const monitors::MonitorStageOutput& mo) {
  for (const auto& d : mo.dc) {
    csv.field(d.time)
        .field(monitors::dcVerdictName(d.verdict))
        .field(d.fgmVectors)
        .field(d.staffBPerpNt)
        .field(d.fgmBPerpNt)
        .field(d.ratio)
        .field(d.staffPhaseDeg)
        .field(d.fgmPhaseDeg)
        .field(d.phaseDifferenceDeg);
    csv.endRow();
  }
}

void writeBandRows(CsvWriter& csv, const monitors::MonitorStageOutput& mo) {
  for (const auto& b : mo.bands) {
    csv.field(b.intervalStart)
        .field(b.intervalEnd)
        .field(b.band)
        .field(monitors::bandVerdictName(b.verdict))
        .field(b.binsWithSignal)
        .field(b.amplitudeRatio)
        .field(b.phaseDeg)
        .field(b.coherence)
        .field(b.staffPsdNt2PerHz)
        .field(b.fgmPsdNt2PerHz);
    csv.endRow();
  }
}

void writeWaveRows(CsvWriter& csv, const monitors::MonitorStageOutput& mo) {
  for (const auto& c : mo.cells)
    for (const auto& p : c.bins) {
      if (!p.analysed) continue;
      csv.field(c.start)
          .field(c.end)
          .field(p.frequencyHz)
          .field(p.psdTraceNt2PerHz)
          .field(p.planarity)
          .field(p.ellipticity)
          .field(monitors::polarisationSenseName(p.sense))
          .field(p.thetaKbDeg)
          .field(p.phiDeg);
      csv.endRow();
    }
}

void writeNoiseRows(CsvWriter& csv, const monitors::MonitorStageOutput& mo) {
  for (const auto& n : mo.noise) {
    const char* rate = n.rate == core::BitRate::kNbr ? "nbr" : "hbr";
    for (const auto& b : n.bands) {
      const auto& lim = n.bandLimits.at(static_cast<std::size_t>(b.band));
      csv.field(n.start).field(n.end).field(rate).field("band");
      csv.field(lim.lowHz).field(lim.highHz);
      csv.field(b.ratio[0]).field(b.ratio[1]).field(b.ratio[2]);
      csv.field(static_cast<int>(b.flags)).field("").field("");
      csv.endRow();
    }
    for (const auto& l : n.lines) {
      csv.field(n.start).field(n.end).field(rate).field("line");
      for (int i = 0; i < 6; ++i) csv.field("");
      csv.field(l.frequencyHz).field(l.peakRatio);
      csv.endRow();
    }
  }
}

void MonitorsCsvs::write(const monitors::MonitorStageOutput& mo) {
  if (dc.csv) writeDcRows(*dc.csv, mo);
  if (bands.csv) writeBandRows(*bands.csv, mo);
  if (waves.csv) writeWaveRows(*waves.csv, mo);
  if (noise.csv) writeNoiseRows(*noise.csv, mo);
}

// One file through the front end, the spacecraft pipeline and the monitor stage, the results
// written as they come. Construction opens the outputs (in the command's order of errors).
class MonitorsRun {
 public:
  MonitorsRun(const Args& args, const transport::DaemonConfig& cfg, const std::string& file,
              std::istream& in);
  void run();  // the whole file, then the flushes
  bool closeOutputs();
  JsonObject summary() const;
  const telemetry::RawFileReader& reader() const { return reader_; }
  const telemetry::FrontEndCounters& counters() const { return frontEnd_.counters(); }

 private:
  void open(int id);  // the pipeline of spacecraft `id`
  void countLines();
  void write();
  void feed();

  const transport::DaemonConfig& cfg_;
  std::string file_;
  MonitorsCsvs csvs_;
  telemetry::RawFileReader reader_;
  telemetry::TelemetryFrontEnd frontEnd_;
  std::optional<int> sc_;
  calibration::TransferFunctionSet tables_;
  std::unique_ptr<pipeline::SpacecraftPipeline> pipe_;
  const monitors::MonitorStageConfig& monitorConfig_;
  monitors::MonitorStage stage_;
  std::unique_ptr<MonitorsNetcdf> netcdf_;
  monitors::MonitorStageOutput mo_;
  std::map<std::string, std::uint64_t> linesSeen_;  // "50.0" Hz -> intervals it was found in
  std::vector<telemetry::FrontEndItem> items_;
  pipeline::PipelineOutput po_;
  std::uint64_t otherSpacecraft_ = 0;
};

MonitorsRun::MonitorsRun(const Args& args, const transport::DaemonConfig& cfg,
                         const std::string& file, std::istream& in)
    : cfg_(cfg),
      file_(file),
      csvs_(args),
      reader_(in, telemetry::RawInputPolicy::kSniffBytes),
      frontEnd_(cfg.apidMap, cfg.tracker),
      sc_(spacecraftOption(args)),
      tables_(calibration::TransferFunctionSet::load(cfg.transferFunctions, cfg.spacecraftIds())),
      monitorConfig_(cfg.monitors.stage),
      stage_(monitorConfig_,
             monitorConfig_.noiseEnabled ? std::optional(cfg.monitors.curve()) : std::nullopt) {
  if (auto out = args.option("out"))
    netcdf_ = std::make_unique<MonitorsNetcdf>(
        *out, monitorConfig_,
        std::vector<products::Attribute>{{"source", products::AttrValue::str(file)},
                                         {"configuration", products::AttrValue::str(cfg.path)}});
  if (sc_) open(*sc_);
}

void MonitorsRun::open(int id) {
  const pipeline::PipelineConfig* pc = nullptr;
  for (const auto& p : cfg_.spacecraft)
    if (p.spacecraft == id) pc = &p;
  if (!pc) throw std::runtime_error("spacecraft " + std::to_string(id) + " is not in " + cfg_.path);
  pipeline::RateCalibrations r;
  r.nbr = std::make_shared<const calibration::Calibration>(cfg_.nbr, 25.0,
                                                           tables_.get(id, core::BitRate::kNbr));
  r.hbr = std::make_shared<const calibration::Calibration>(cfg_.hbr, 450.0,
                                                           tables_.get(id, core::BitRate::kHbr));
  pipe_ = std::make_unique<pipeline::SpacecraftPipeline>(*pc, r);
}

void MonitorsRun::countLines() {
  for (const auto& n : mo_.noise)
    for (const auto& l : n.lines) {
      char f[32];
      std::snprintf(f, sizeof f, "%.1f", l.frequencyHz);
      ++linesSeen_[f];
    }
}

void MonitorsRun::write() {
  countLines();
  csvs_.write(mo_);
  if (netcdf_) netcdf_->append(mo_);
  mo_.clear();
}

void MonitorsRun::feed() {
  for (const auto& item : items_) {
    const int itemSc = telemetry::itemSpacecraft(item);
    if (!sc_) {
      sc_ = itemSc;
      open(itemSc);
    }
    if (itemSc != *sc_) {
      ++otherSpacecraft_;
      continue;
    }
    stage_.push(item, *pipe_);
    pipe_->push(item, po_);
    stage_.process(po_, *pipe_, mo_);
    po_.clear();
    write();
  }
  items_.clear();
}

void MonitorsRun::run() {
  std::span<const std::uint8_t> packet;
  std::uint64_t offset = 0;
  while (reader_.next(packet, offset)) {
    frontEnd_.push(packet, items_);
    feed();
  }
  frontEnd_.flush(items_);
  feed();
  if (pipe_) {
    pipe_->flush(po_);
    stage_.process(po_, *pipe_, mo_);
  }
  stage_.flush(mo_);
  write();
}

bool MonitorsRun::closeOutputs() {
  const bool outputOk = csvs_.close();
  if (netcdf_) netcdf_->close(stage_);
  return outputOk;
}

JsonObject MonitorsRun::summary() const {
  const auto& x = stage_.xcal();
  JsonObject verdicts;
  for (std::size_t v = 0; v < monitors::kDcVerdictCount; ++v)
    verdicts.add(monitors::dcVerdictName(static_cast<monitors::DcVerdict>(v)),
                 x.verdictCount(static_cast<monitors::DcVerdict>(v)));
  JsonObject dc;
  for (std::size_t w = 0; w < x.windows(); ++w)
    dc.add("window_" + std::to_string(w), statistics(x.dcStatistics(w)));
  JsonObject bands;
  for (std::size_t b = 0; b < monitorConfig_.xcal.waveform.bands.size(); ++b)
    for (std::size_t w = 0; w < x.windows(); ++w)
      bands.add("band_" + std::to_string(b) + "_window_" + std::to_string(w),
                statistics(x.bandStatistics(b, w)));
  const auto& c = frontEnd_.counters();
  const auto& m = stage_.counts();
  const auto& pol = stage_.polarisation().totals();
  // The lines found, by frequency rounded to the bin: how often each was seen.
  JsonObject noiseLines;
  for (const auto& [f, n] : linesSeen_) noiseLines.add(f, n);
  JsonObject summary;
  summary.add("file", file_)
      .add("spacecraft", sc_.value_or(0))
      .add("packets", c.packets)
      .add("rejected", c.rejectedTotal())
      .add("fgm_packets", m.fgmPackets)
      .add("fgm_vectors", m.fgmVectors)
      .add("fgm_invalid_vectors", c.fgmInvalidVectors)
      .add("dc_verdicts", verdicts)
      .add("dc_statistics", dc)
      .add("band_statistics", bands)
      .add("polarisation_bins_analysed", static_cast<std::uint64_t>(pol.analysed))
      .add("polarisation_bins_below_threshold", static_cast<std::uint64_t>(pol.belowThreshold))
      .add("cells_invalid", m.cellsInvalid)
      .add("cells_without_b0", m.cellsWithoutB0)
      .add("samples_other_rate", m.samplesOtherRate)
      .add("noise_intervals", m.noiseIntervals)
      .add("noise_intervals_flagged", m.noiseFlagged)
      .add("noise_lines", noiseLines)
      .add("noise_lines_dropped", m.noiseLinesDropped)
      .add("other_spacecraft_items_ignored", otherSpacecraft_);
  return summary;
}

}  // namespace

int monitorsCommand(int argc, char** argv) {
  Args args(argc, argv, 2, {"help", "allow-cut-ends"},
            {"config", "sc", "dc-csv", "bands-csv", "waves-csv", "noise-csv", "out",
             "max-skipped-fraction"});
  if (args.flag("help")) {
    std::fputs(kHelp, stdout);
    return 0;
  }
  if (args.positionals().size() != 1) throw UsageError("give exactly one FILE");
  const std::string file = args.positionals()[0];
  spacecraftOption(args);  // a bad --sc is a usage error before anything is read
  const auto cfg = transport::loadDaemonConfig(args.require("config"), "");
  const telemetry::RawInputPolicy policy = rawInputPolicyFromArgs(args);
  if (!rawInputPathUsable("monitors", file)) return 1;
  std::ifstream in(file, std::ios::binary);
  if (!in) {
    std::fprintf(stderr, "staff monitors: cannot open %s\n", file.c_str());
    return 1;
  }
  MonitorsRun run(args, cfg, file, in);
  run.run();
  const bool outputOk = run.closeOutputs();
  std::printf("%s\n", run.summary().str().c_str());
  if (!outputOk) {
    std::fprintf(stderr, "staff monitors: could not write a CSV output\n");
    return 1;
  }
  const auto& c = run.counters();
  const std::uint64_t valid = c.accepted[0] + c.accepted[1] + c.accepted[2] + c.accepted[3];
  const bool input = rawInputAcceptable("monitors", file, run.reader(), valid, policy);
  return input && !run.reader().inputError() ? 0 : 1;
}

}  // namespace staff::cli
