// staff calibrate: a raw packet file (or a CSV of volts) through the same pipeline as staffd, in
// batch mode (throughput latency, FFTW wisdom), to a netCDF-4, CDF or CSV product (src/products).
#include <malloc.h>
#include <sys/mman.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>

#include "calibration/Fft.hpp"
#include "calibration/KernelDesign.hpp"
#include "calibration/TransferFunctionSet.hpp"
#include "common/Args.hpp"
#include "common/DefaultConfig.hpp"
#include "common/Json.hpp"
#include "common/Progress.hpp"
#include "config/DaemonCalibrations.hpp"
#include "config/DaemonConfig.hpp"
#include "core/Sha256.hpp"
#include "pipeline/SpacecraftPipeline.hpp"
#include "products/ProductSink.hpp"
#include "staff/BuildInfo.hpp"
#include "staff/Commands.hpp"
#include "staff/TelemetryOptions.hpp"
#include "telemetry/RawFileReader.hpp"
#include "telemetry/TelemetryFrontEnd.hpp"

namespace staff::cli {
namespace {

constexpr const char* kHelp = R"(usage: staff calibrate FILE [--config CFG] [options]
       staff calibrate FILE --volts-csv --rate-hz FS --tables PREFIX [options]

Calibrates a raw packet file (ICD 1) through the same pipeline as staffd, in batch mode (full FFT
blocks, FFTW wisdom), and writes a product: a netCDF-4 or CDF file (the calibrated waveform, its
quality flags and segments, the spin-plane DC field at its cadence, optionally a spectrogram, and
the metadata that describes them: docs/products.md), or CSV rows
  tt2000_ns,bx_nt,by_nt,bz_nt,quality
one per input sample (quality: bit set of docs/calibration.md).

  --config CFG            daemon configuration: APIDs, tables, calibration parameters, frames,
                          fft.wisdom_file; default staffd's (/etc/staff/staffd.textproto when
                          installed, the source tree's config/staffd.textproto when run from the
                          build directory)
  --preset caa|themis|staff  calibration preset (overrides the configuration's)
  --frame scs|dss|sr2|isr2|gse  output frame (default dss); scs: the sensor axes x, y, z as the
                          transfer functions are (no permutation to DSS: THEMIS/SPEDAS use)
  --with-dc               add the spin-plane DC field back (paper step 5; sr2, isr2, gse)
  --out OUT               output file (default stdout, CSV); the format follows the extension
                          (.nc: netCDF-4, .cdf: CDF, anything else: CSV) unless --format says
  --format nc|cdf|csv     output format
  --deflate N             compression of netCDF (deflate + shuffle) and CDF (GZIP) variables,
                          0 (none, the default: fastest) to 9
  --spectra               also the spectrogram (netCDF/CDF): Welch PSD of the SR2 waveform with
                          the spectra topic's parameters, over intervals aligned in UTC
  --from T, --until T     write only samples (DC values, spectra) with T_from <= time < T_until
                          (UTC ISO 8601, e.g. 2003-01-01T00:00:00Z, or TT2000 ns)
  --time tt2000|iso|both  CSV first column(s): tt2000_ns (default), time_utc (ISO 8601 UTC with
                          nanoseconds, leap-second aware, e.g. 2016-12-31T23:59:60.500000000Z),
                          or both
  --header-comments       CSV: '# name: value' lines first with the metadata of a product file
  --dc-out DC.csv         CSV output only: spin-plane DC field per sample:
                          tt2000_ns,bx_sr2_nt,by_sr2_nt,b_perp_nt,phase_deg,theta_deg
  --input-name TEXT       what the product's input_file attribute says (default FILE)
  --wisdom FILE|off       FFTW wisdom file, with a configuration whose fft.effort is MEASURE
                          (default: its fft.wisdom_file, else $XDG_CACHE_HOME/staff/fftw-wisdom or
                          ~/.cache/staff/fftw-wisdom); the default ESTIMATE plans need none
  --sc N                  spacecraft to calibrate when the file holds several
  --quiet                 no progress on stderr
  --max-skipped-fraction F  a raw packet file with more octets belonging to no packet than this
                          fraction is wrong input (default 0.1). A file with no valid packet,
                          or one that ends inside a packet, exits 1 too, saying what it holds
  --allow-cut-ends        FILE is a byte range of a longer recording: a packet cut at its start
                          or end is skipped, not an error

A summary JSON object goes to stderr at the end. Files are written under a temporary name and
renamed when complete. SOURCE_DATE_EPOCH (seconds), when set, is the creation time written into
product files (reproducible reruns).

Volts input (--volts-csv): FILE is a CSV t_s,x_v,y_v,z_v in SCS sampled at --rate-hz, with
transfer functions PREFIX_x.csv, PREFIX_y.csv, PREFIX_z.csv. The spin fit and despin need
--spin-period-s and --spin-phase0-deg (phase of SRS X at t = 0); without them the fit is off
and only --frame dss or scs is possible. --nkern, --nshift, --f-cut-hz override the preset
(default caa).
)";

enum class Format { kCsv, kNetcdf, kCdf };

Format formatOf(const Args& args) {
  if (auto f = args.option("format")) {
    if (*f == "nc" || *f == "netcdf") return Format::kNetcdf;
    if (*f == "cdf") return Format::kCdf;
    if (*f == "csv") return Format::kCsv;
    throw UsageError("--format must be nc, cdf or csv, got '" + *f + "'");
  }
  const std::string out = args.option("out").value_or("");
  const std::string ext = std::filesystem::path(out).extension().string();
  if (ext == ".nc" || ext == ".nc4") return Format::kNetcdf;
  if (ext == ".cdf") return Format::kCdf;
  return Format::kCsv;
}

std::optional<core::Tt2000Ns> timeBound(const Args& args, const char* name) {
  const auto v = args.option(name);
  if (!v) return std::nullopt;
  if (auto t = core::parseUtcIso(*v)) return t;
  char* end = nullptr;
  const long long ns = std::strtoll(v->c_str(), &end, 10);
  if (!v->empty() && end && *end == '\0') return static_cast<core::Tt2000Ns>(ns);
  throw UsageError(std::string("--") + name +
                   " must be UTC ISO 8601 (2003-01-01T00:00:00Z) or TT2000 ns, got '" + *v + "'");
}

products::ProductOptions productOptions(const Args& args, const transport::OutputSpec* output) {
  products::ProductOptions o;
  const auto frame = products::parseOutFrame(args.option("frame").value_or("dss"));
  if (!frame)
    throw UsageError("--frame must be scs, dss, sr2, isr2 or gse, got '" +
                     args.option("frame").value_or("") + "'");
  o.frame = *frame;
  o.withDc = args.flag("with-dc");
  o.spectra = args.flag("spectra");
  if (output) {
    o.dcCadenceS = output->dcCadenceS;
    o.spectraConfig.intervalS = output->spectraIntervalS;
    o.spectraConfig.nfftNbr = output->spectraNfftNbr;
    o.spectraConfig.nfftHbr = output->spectraNfftHbr;
  }
  o.keepFrom = timeBound(args, "from");
  o.keepUntil = timeBound(args, "until");
  const double level = args.number("deflate", 0.0);
  if (!(level >= 0 && level <= 9) || std::floor(level) != level)
    throw UsageError("--deflate must be 0..9");
  o.compressionLevel = static_cast<int>(level);
  return o;
}

// Creation time, ISO 8601 UTC: SOURCE_DATE_EPOCH (reproducible reruns) or now.
std::string isoNow() {
  std::time_t t = std::time(nullptr);
  if (const char* sde = std::getenv("SOURCE_DATE_EPOCH"); sde && *sde)
    t = static_cast<std::time_t>(std::strtoll(sde, nullptr, 10));
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

// Output file opened under a temporary name, renamed over the final name by commit().
class OutputFile {
 public:
  explicit OutputFile(const std::optional<std::string>& path) : path_(path.value_or("")) {
    if (!path_.empty()) tmp_ = path_ + ".partial." + std::to_string(::getpid());
  }
  ~OutputFile() {
    close();
    if (!tmp_.empty() && !committed_) std::remove(tmp_.c_str());
  }
  const std::string& writePath() const { return tmp_; }  // empty: stdout
  std::FILE* stream() {
    if (!file_) {
      file_ = tmp_.empty() ? stdout : std::fopen(tmp_.c_str(), "w");
      if (!file_) throw std::runtime_error("cannot write " + tmp_);
    }
    return file_;
  }
  void commit() {
    close();
    if (tmp_.empty()) return;
    if (std::rename(tmp_.c_str(), path_.c_str()) != 0)
      throw std::runtime_error("cannot rename " + tmp_ + " to " + path_);
    committed_ = true;
  }

 private:
  void close() {
    if (file_ && file_ != stdout) std::fclose(file_);
    if (file_ == stdout) std::fflush(stdout);
    file_ = nullptr;
  }
  std::string path_, tmp_;
  std::FILE* file_ = nullptr;
  bool committed_ = false;
};

std::string commandLine(int argc, char** argv) {
  std::string s;
  for (int i = 0; i < argc; ++i) s += (i ? " " : "") + std::string(argv[i]);
  return s;
}

// The product's writer: an archive file or CSV, and the sink in front of it.
struct Product {
  Format format = Format::kCsv;
  OutputFile out;
  OutputFile dcOut;
  std::unique_ptr<products::ProductBackend> backend;
  std::unique_ptr<products::ProductSink> sink;

  Product(const Args& args, const products::ProductOptions& options,
          const products::ProductInfo& info)
      : format(formatOf(args)), out(args.option("out")), dcOut(args.option("dc-out")) {
    if (format != Format::kCsv && !args.option("out"))
      throw UsageError("netCDF and CDF need --out FILE");
    if (args.option("dc-out") && format != Format::kCsv)
      throw UsageError("--dc-out goes with CSV output only");
    if (format != Format::kCsv && (args.option("time") || args.flag("header-comments")))
      throw UsageError("--time and --header-comments are CSV options");
    if (format == Format::kCsv && options.spectra)
      throw UsageError("--spectra needs a netCDF or CDF output");
    const auto globals = products::globalAttributes(info, options);
    if (format == Format::kCsv) {
      const std::string t = args.option("time").value_or("tt2000");
      const products::CsvTime time = t == "tt2000" ? products::CsvTime::kTt2000
                                     : t == "iso"  ? products::CsvTime::kIso
                                     : t == "both"
                                         ? products::CsvTime::kBoth
                                         : throw UsageError("--time must be tt2000, iso or both");
      backend = std::make_unique<products::CsvBackend>(
          out.stream(), args.option("dc-out") ? dcOut.stream() : nullptr, time,
          args.flag("header-comments") ? globals : std::vector<products::Attribute>{});
    } else {
      auto file = format == Format::kNetcdf
                      ? products::openNetcdf(out.writePath(), options.compressionLevel)
                      : products::openCdf(out.writePath(), options.compressionLevel);
      backend = std::make_unique<products::ArchiveBackend>(
          std::move(file), products::productVariables(options), globals);
    }
    sink = std::make_unique<products::ProductSink>(options, *backend,
                                                   args.option("dc-out").has_value());
  }
  products::RunSummary summary;  // after finish()

  // Completes the file, then renames it (the writers are gone before their FILEs are closed).
  void finish() {
    sink->finish();
    summary = sink->summary();
    sink.reset();
    backend.reset();
    out.commit();
    if (format == Format::kCsv) dcOut.commit();
  }
};

// Tables of one spacecraft and rate: file names and SHA-256 (those that exist: derived tables, as
// SC1 from the mean, are named by the files they come from in the configuration).
std::vector<std::pair<std::string, std::string>> tableHashes(const std::string& dir, int sc,
                                                             core::BitRate rate) {
  std::vector<std::pair<std::string, std::string>> out;
  for (int axis = 0; axis < 3; ++axis) {
    const std::string name = calibration::tableFileName(sc, rate, axis);
    if (auto h = core::sha256File((std::filesystem::path(dir) / name).string()))
      out.emplace_back(name, *h);
  }
  return out;
}

products::ProductInfo baseInfo(int argc, char** argv, const Args& args, const std::string& file) {
  products::ProductInfo info;
  info.inputFile = args.option("input-name").value_or(file);
  info.inputSha256 = core::sha256File(file).value_or("unreadable");
  info.softwareVersion = STAFF_BUILD_VERSION;
  info.softwareCommit = STAFF_BUILD_COMMIT;
  info.creationTime = isoNow();
  info.commandLine = commandLine(argc, argv);
  info.logicalFileId = std::filesystem::path(args.option("out").value_or("stdout")).stem().string();
  return info;
}

// FFTW wisdom of this run: --wisdom, else the configured one.
struct Wisdom {
  std::string path;
  calibration::WisdomFileStatus loaded;
  explicit Wisdom(std::string p) : path(std::move(p)), loaded(calibration::importWisdomFile(path)) {
    if (loaded.warning()) std::fprintf(stderr, "staff calibrate: %s\n", loaded.message.c_str());
  }
  calibration::WisdomSaveResult save() const {
    auto r = calibration::exportWisdomFile(path);
    if (r.failed) std::fprintf(stderr, "staff calibrate: %s\n", r.message.c_str());
    return r;
  }
  static const char* kindName(calibration::WisdomFileStatus::Kind k) {
    using K = calibration::WisdomFileStatus::Kind;
    switch (k) {
      case K::kLoaded:
        return "loaded";
      case K::kAbsent:
        return "absent";
      case K::kDisabled:
        return "off";
      case K::kUnreadable:
        return "unreadable";
      case K::kCorrupt:
        return "corrupt";
      case K::kOtherBuild:
        return "other_fftw_build";
      case K::kOtherMachine:
        return "other_machine";
    }
    return "?";
  }
};

void addSummary(JsonObject& summary, const Product& product, const Wisdom& wisdom,
                bool wisdomSaved) {
  const auto& s = product.summary;
  summary.add("samples_out", s.samples)
      .add("dc_values", s.dcValues)
      .add("spectra", s.spectra)
      .add("format", product.format == Format::kCsv      ? "csv"
                     : product.format == Format::kNetcdf ? "netcdf"
                                                         : "cdf")
      .add("fftw_wisdom", Wisdom::kindName(wisdom.loaded.kind))
      .add("fftw_wisdom_saved", wisdomSaved);
}

// The configuration of a packet file's calibration: --config (the default is looked up only
// without it: it throws when there is none to find) with --preset; --wisdom needs MEASURE plans.
transport::DaemonConfig packetConfig(const Args& args) {
  const auto configArg = args.option("config");
  auto cfg = transport::loadDaemonConfig(configArg ? *configArg : defaultConfigPath(),
                                         args.option("preset").value_or(""));
  const bool measure = !cfg.spacecraft.empty() && cfg.spacecraft.front().deconvolver.effort ==
                                                      calibration::FftEffort::kMeasure;
  if (args.option("wisdom") && !measure)
    throw UsageError(
        "--wisdom applies with fft { effort: MEASURE } in the configuration (the default "
        "ESTIMATE plans use no wisdom: docs/performance.md, \"FFT planning\")");
  return cfg;
}

// A raw packet file through the front end and the spacecraft pipeline into the product, which
// is opened once the spacecraft is known (its id and calibration go into the file).
class PacketCalibration {
 public:
  PacketCalibration(int argc, char** argv, const Args& args, const transport::DaemonConfig& cfg,
                    const products::ProductOptions& options, const std::string& file,
                    std::istream& in);
  // Reads the file to its end (progress against `size` bytes, 0: unknown), flushes the pipeline
  // and completes the product.
  void run(std::uintmax_t size);
  void progressDone() { progress_->done(product_->summary.samples); }
  JsonObject summary() const;
  const Product& product() const { return *product_; }
  const telemetry::RawFileReader& reader() const { return reader_; }
  const telemetry::FrontEndCounters& counters() const { return frontEnd_.counters(); }
  std::uint64_t otherSpacecraft() const { return otherSpacecraft_; }

 private:
  void open(int id);
  void feed(const std::vector<telemetry::FrontEndItem>& released);

  const Args& args_;
  const transport::DaemonConfig& cfg_;
  const products::ProductOptions& options_;
  std::string file_;
  telemetry::RawFileReader reader_;
  telemetry::TelemetryFrontEnd frontEnd_;
  std::optional<int> sc_;
  calibration::TransferFunctionSet tables_;
  products::ProductInfo info_;
  std::unique_ptr<pipeline::SpacecraftPipeline> pipe_;
  std::unique_ptr<Product> product_;
  std::optional<Progress> progress_;
  pipeline::PipelineOutput po_;
  std::uint64_t otherSpacecraft_ = 0;
};

PacketCalibration::PacketCalibration(int argc, char** argv, const Args& args,
                                     const transport::DaemonConfig& cfg,
                                     const products::ProductOptions& options,
                                     const std::string& file, std::istream& in)
    : args_(args),
      cfg_(cfg),
      options_(options),
      file_(file),
      reader_(in, telemetry::RawInputPolicy::kSniffBytes),
      frontEnd_(cfg.apidMap, cfg.tracker),
      sc_(spacecraftOption(args)),
      // Every configured spacecraft's tables, as staffd loads them (a table of another spacecraft
      // that staffd would refuse is refused here too); the calibration ids are staffd's.
      tables_(calibration::TransferFunctionSet::load(cfg.transferFunctions, cfg.spacecraftIds())),
      info_(baseInfo(argc, argv, args, file)) {
  info_.preset = cfg.preset;
  if (sc_) open(*sc_);
  progress_.emplace("staff calibrate", !args.flag("quiet"));
}

void PacketCalibration::open(int id) {
  const pipeline::PipelineConfig* pc = nullptr;
  for (const auto& p : cfg_.spacecraft) {
    if (p.spacecraft == id) pc = &p;
  }
  if (!pc) throw std::runtime_error("spacecraft " + std::to_string(id) + " is not in " + cfg_.path);
  info_.spacecraft = id;
  for (const auto rate : {core::BitRate::kNbr, core::BitRate::kHbr}) {
    const auto& params = rate == core::BitRate::kNbr ? cfg_.nbr : cfg_.hbr;
    info_.rates.push_back({std::string(core::bitRateName(rate)), params,
                           transport::rateCalibrationId(params, tables_, id, rate),
                           tableHashes(cfg_.transferFunctions.directory, id, rate)});
  }
  product_ = std::make_unique<Product>(args_, options_, info_);
  pipeline::PipelineConfig batch = *pc;
  batch.deconvolver.latency = calibration::DeconvolverLatency::kThroughput;  // full FFT blocks
  batch.gseVectors = options_.frame == products::OutFrame::kGse;  // the only frame using it
  pipeline::RateCalibrations r;
  r.nbr = std::make_shared<const calibration::Calibration>(cfg_.nbr, 25.0,
                                                           tables_.get(id, core::BitRate::kNbr));
  r.hbr = std::make_shared<const calibration::Calibration>(cfg_.hbr, 450.0,
                                                           tables_.get(id, core::BitRate::kHbr));
  pipe_ = std::make_unique<pipeline::SpacecraftPipeline>(batch, r);
  // Hand the output on in pieces (one CAA HBR FFT block is 12 290 samples).
  pipe_->setOutputChunk(4096, [this](pipeline::PipelineOutput& po) {
    product_->sink->add(po);
    po.clear();
  });
}

void PacketCalibration::feed(const std::vector<telemetry::FrontEndItem>& released) {
  for (const auto& item : released) {
    const int itemSc = telemetry::itemSpacecraft(item);
    if (!sc_) {
      sc_ = itemSc;
      open(itemSc);
    }
    if (itemSc != *sc_) {
      ++otherSpacecraft_;
      continue;
    }
    po_.clear();
    pipe_->push(item, po_);
    product_->sink->add(po_);
  }
}

void PacketCalibration::run(std::uintmax_t size) {
  std::vector<telemetry::FrontEndItem> items;
  std::span<const std::uint8_t> packet;
  std::uint64_t offset = 0;
  while (reader_.next(packet, offset)) {
    items.clear();
    frontEnd_.push(packet, items);
    feed(items);
    progress_->update(
        static_cast<double>(offset) / static_cast<double>(std::max<std::uintmax_t>(size, 1)),
        product_ ? product_->sink->summary().samples : 0);
  }
  items.clear();
  frontEnd_.flush(items);
  feed(items);
  if (!product_) open(cfg_.spacecraft.front().spacecraft);  // no science at all: an empty product
  po_.clear();
  pipe_->flush(po_);
  product_->sink->add(po_);
  product_->finish();
}

JsonObject PacketCalibration::summary() const {
  const auto& c = frontEnd_.counters();
  JsonObject summary;
  summary.add("file", file_)
      .add("spacecraft", sc_.value_or(0))
      .add("packets", c.packets)
      .add("rejected", c.rejectedTotal())
      .add("segments", c.segments)
      .add("missing_samples", c.missingSamples)
      .add("samples_in", pipe_->samplesIn());
  return summary;
}

// Refused input leaves no product behind that could pass for a calibration of it.
void removeProducts(const Args& args) {
  for (const char* name : {"out", "dc-out"})
    if (auto path = args.option(name); path && std::filesystem::remove(*path))
      std::fprintf(stderr, "staff calibrate: %s removed (refused input)\n", path->c_str());
}

int calibratePackets(int argc, char** argv, const Args& args, const std::string& file) {
  const auto cfg = packetConfig(args);
  const Wisdom wisdom(args.option("wisdom") ? calibration::resolveWisdomPath(*args.option("wisdom"))
                                            : cfg.fftWisdomFile);
  const auto options = productOptions(args, &cfg.output);
  const telemetry::RawInputPolicy policy = rawInputPolicyFromArgs(args);
  if (!rawInputPathUsable("calibrate", file)) return 1;
  std::ifstream in(file, std::ios::binary);
  if (!in) {
    std::fprintf(stderr, "staff calibrate: cannot open %s\n", file.c_str());
    return 1;
  }
  std::error_code sizeError;
  auto size = std::filesystem::file_size(file, sizeError);
  if (sizeError) size = 0;  // a FIFO or a device: no progress fraction
  PacketCalibration run(argc, argv, args, cfg, options, file, in);
  run.run(size);
  const bool wisdomSaved = wisdom.save().written;
  run.progressDone();
  JsonObject summary = run.summary();
  addSummary(summary, run.product(), wisdom, wisdomSaved);
  summary.add("other_spacecraft_items_ignored", run.otherSpacecraft())
      .add("skipped_bytes", run.reader().stats().skippedBytes);
  std::fprintf(stderr, "%s\n", summary.str().c_str());
  const auto& c = run.counters();
  const std::uint64_t valid = c.accepted[0] + c.accepted[1] + c.accepted[2] + c.accepted[3];
  const bool input = rawInputAcceptable("calibrate", file, run.reader(), valid, policy);
  if (!input) removeProducts(args);
  return input && !run.reader().inputError() ? 0 : 1;
}

// --volts-csv: the preset (default caa) with --nkern, --nshift, --f-cut-hz; without the spin
// (`spin` false) no spin tone to fit, nor to track.
calibration::CalibrationParams voltsParams(const Args& args, std::int64_t fs, bool spin) {
  const auto core = core::BitRate::kNbr;  // calibration key only: the clock runs at --rate-hz
  calibration::CalibrationParams p = calibration::CalibrationParams::preset(
      args.option("preset").value_or("caa"), fs >= 450 ? core::BitRate::kHbr : core);
  if (auto v = args.option("nkern")) p.nkern = std::stoi(*v);
  if (auto v = args.option("nshift")) p.nshift = std::stoi(*v);
  if (auto v = args.option("f-cut-hz")) p.fCutHz = std::stod(*v);
  if (!spin && p.fit == calibration::FitModel::kSpinTone) {  // no spin tone to fit, nor to track
    p.fit = calibration::FitModel::kMean;
    p.toneTracking = calibration::ToneTracking::kOff;
    p.toneChangeFlagNt = 0.0;
    p.fitSpan = calibration::FitSpan{};  // the span combines spin fits: none to combine
  }
  return p;
}

// The product's calibration of --volts-csv: the tables PREFIX_{x,y,z}.csv with their SHA-256, and
// an id of the parameters, the tables' hashes and the rate.
products::RateCalibrationInfo voltsCalibrationInfo(const calibration::CalibrationParams& p,
                                                   const std::string& prefix, std::int64_t fs) {
  products::RateCalibrationInfo r;
  r.rate = "volts";
  r.params = p;
  std::string tablesSha;
  for (const char* axis : {"_x.csv", "_y.csv", "_z.csv"}) {
    const std::string path = prefix + axis;
    r.tables.emplace_back(std::filesystem::path(path).filename().string(),
                          core::sha256File(path).value_or("unreadable"));
    tablesSha += r.tables.back().second;
  }
  const std::string text = p.describe() + ";tables=" + tablesSha + ";rate_hz=" + std::to_string(fs);
  r.calibrationId = calibration::hex64(calibration::fnv1a(text.data(), text.size()));
  return r;
}

// The t_s,x_v,y_v,z_v rows (comments, empty lines and a t_s header skipped).
void readVoltsCsv(std::istream& in, const std::string& file, std::vector<double>& times,
                  std::vector<std::array<double, 3>>& volts) {
  std::string line;
  int lineNo = 0;
  while (std::getline(in, line)) {
    ++lineNo;
    if (line.empty() || line[0] == '#' || (lineNo == 1 && line.rfind("t_s", 0) == 0)) continue;
    std::stringstream ss(line);
    std::string a, b, c, d;
    if (!std::getline(ss, a, ',') || !std::getline(ss, b, ',') || !std::getline(ss, c, ',') ||
        !std::getline(ss, d, ','))
      throw std::runtime_error(file + ":" + std::to_string(lineNo) + ": expected t_s,x_v,y_v,z_v");
    times.push_back(std::stod(a));
    volts.push_back({std::stod(b), std::stod(c), std::stod(d)});
  }
}

// --spin-period-s, --spin-phase0-deg: sun pulses where phi = 0 (phi0 of the default chain):
// phi(t) = phase0 + 2 pi (t - t_first) / T, over the span of the samples and one period more.
void addVoltsSunPulses(const Args& args, core::Tt2000Ns t0, double span,
                       pipeline::SpacecraftPipeline& pipe, pipeline::PipelineOutput& po) {
  const double period = args.number("spin-period-s", 0.0);
  const double phase0 = args.number("spin-phase0-deg", 0.0) / 360.0;
  if (!(period > 0.0)) throw UsageError("--spin-period-s must be > 0");
  for (double turn = std::floor(phase0) - 1;; turn += 1.0) {
    const double t = (turn + 1.0 - phase0) * period;  // phase reaches a whole turn
    if (t > span + period) break;
    pipe.addSunPulse(t0 + static_cast<std::int64_t>(std::llround(t * 1e9)), period, po);
  }
}

// The volts through the pipeline into the product: consecutive runs whose times follow
// t0 + k / fs (within 1/4 sample) form one segment.
void pushVoltsSegments(const std::vector<double>& times,
                       const std::vector<std::array<double, 3>>& volts, double rateHz,
                       pipeline::SpacecraftPipeline& pipe, pipeline::PipelineOutput& po,
                       Product& product) {
  const auto fs = static_cast<std::int64_t>(rateHz);
  std::size_t start = 0;
  const std::vector<core::QualityFlags> noFlags(volts.size(), 0);
  for (std::size_t i = 1; i <= times.size(); ++i) {
    const bool breakHere = i == times.size() || std::abs((times[i] - times[start]) * rateHz -
                                                         static_cast<double>(i - start)) > 0.25;
    if (!breakHere) continue;
    const core::SampleClock clock(static_cast<core::Tt2000Ns>(std::llround(times[start] * 1e9)),
                                  fs);
    // NBR: the calibration key only (both rates hold the same calibration here).
    pipe.pushVolts(core::BitRate::kNbr, true, clock, std::span(volts).subspan(start, i - start),
                   std::span(noFlags).subspan(start, i - start), po);
    product.sink->add(po);
    po.clear();
    start = i;
  }
}

// --volts-csv: t_s,x_v,y_v,z_v rows.
int calibrateVolts(int argc, char** argv, const Args& args, const std::string& file) {
  const double rateHz = args.number("rate-hz", 0.0);
  if (!(rateHz >= 1.0) || std::floor(rateHz) != rateHz)
    throw UsageError("--rate-hz must be a whole number of Hz >= 1");
  const auto fs = static_cast<std::int64_t>(rateHz);
  const std::string prefix = args.require("tables");
  const auto options = productOptions(args, nullptr);
  const bool spin = args.option("spin-period-s").has_value();
  if (spin != args.option("spin-phase0-deg").has_value())
    throw UsageError("--spin-period-s and --spin-phase0-deg go together");
  if (!spin && products::frameTakesDc(options.frame))  // sr2, isr2, gse need the spin phase
    throw UsageError("--frame other than dss or scs needs --spin-period-s and --spin-phase0-deg");
  if (args.option("wisdom"))
    throw UsageError(
        "--wisdom applies to packet files with fft { effort: MEASURE } in the "
        "configuration; --volts-csv plans with FFTW_ESTIMATE");
  const Wisdom wisdom("");  // off
  const calibration::CalibrationParams p = voltsParams(args, fs, spin);
  std::array<calibration::TransferFunction, 3> tfs{
      calibration::TransferFunction::load(prefix + "_x.csv"),
      calibration::TransferFunction::load(prefix + "_y.csv"),
      calibration::TransferFunction::load(prefix + "_z.csv")};
  auto cal = std::make_shared<const calibration::Calibration>(p, rateHz, tfs);
  pipeline::PipelineConfig pc;
  pc.deconvolver.latency = calibration::DeconvolverLatency::kThroughput;
  pipeline::SpacecraftPipeline pipe(pc, pipeline::RateCalibrations{cal, cal});
  std::ifstream in(file);
  if (!in) {
    std::fprintf(stderr, "staff calibrate: cannot open %s\n", file.c_str());
    return 1;
  }
  products::ProductInfo info = baseInfo(argc, argv, args, file);
  info.preset = args.option("preset").value_or("caa");
  info.rates.push_back(voltsCalibrationInfo(p, prefix, fs));
  Product product(args, options, info);
  std::vector<std::array<double, 3>> volts;
  std::vector<double> times;
  readVoltsCsv(in, file, times, volts);
  pipeline::PipelineOutput po;
  if (!times.empty()) {
    const core::Tt2000Ns t0 = static_cast<core::Tt2000Ns>(std::llround(times.front() * 1e9));
    if (spin) addVoltsSunPulses(args, t0, times.back() - times.front(), pipe, po);
    pushVoltsSegments(times, volts, rateHz, pipe, po, product);
  }
  pipe.flush(po);
  product.sink->add(po);
  product.finish();
  const bool wisdomSaved = wisdom.save().written;
  JsonObject summary;
  summary.add("file", file).add("samples_in", static_cast<std::uint64_t>(volts.size()));
  addSummary(summary, product, wisdom, wisdomSaved);
  std::fprintf(stderr, "%s\n", summary.str().c_str());
  return 0;
}

// Grows the heap once by `bytes` (address space only: nothing is touched) and asks the kernel to
// back that range with transparent huge pages (madvise MADV_HUGEPAGE; the system's default
// "madvise" mode honours it, "never" ignores it and nothing else changes). The configuration, the
// tables, the history, the block rows, the output chunks and HDF5's buffers are all first touched
// there: a 4 KiB page fault cost about 14 us of CPU on the development VM (docs/performance.md,
// "Batch products"), one 2 MiB fault covers 512 of them at a fraction of that. The heap's free top
// below the first 2 MiB boundary is taken by a block that is never touched (no memory, only
// address space), so that the next allocations start in the huge-page range. Best effort: if the
// heap cannot grow in place (brk), nothing is advised.
void* volatile heapFiller = nullptr;  // heapInHugePages: the block below the huge-page range

void heapInHugePages(std::size_t bytes) {
  constexpr std::uintptr_t kHuge = 2u << 20;
  const auto breakBefore = reinterpret_cast<std::uintptr_t>(sbrk(0));
  mallopt(M_TOP_PAD, static_cast<int>(bytes));
  // More than the top chunk holds: the heap grows by the pad (volatile: GCC removes a malloc
  // whose block is only freed). The block starts where the top chunk did.
  void* volatile probe = malloc(kHuge);
  const auto start = reinterpret_cast<std::uintptr_t>(probe);
  free(probe);
  mallopt(M_TOP_PAD, 128 << 10);  // glibc's default again for any later growth
  const auto end = reinterpret_cast<std::uintptr_t>(sbrk(0));
  const std::uintptr_t lo = (start + kHuge - 1) & ~(kHuge - 1), hi = end & ~(kHuge - 1);
  // The probe must have come from the brk heap, grown by the pad (not under another allocator,
  // e.g. a sanitizer's, whose blocks are elsewhere).
  if (probe == nullptr || end == static_cast<std::uintptr_t>(-1) || start > breakBefore ||
      end < breakBefore + bytes || hi <= lo + kHuge)
    return;
  // The untouched filler up to lo, kept for the life of the process (64 octets short of it: the
  // chunk headers).
  if (lo - start > 64) heapFiller = malloc(lo - start - 64);
  madvise(reinterpret_cast<void*>(lo), hi - lo, MADV_HUGEPAGE);
}

}  // namespace

int calibrateCommand(int argc, char** argv) {
  // Keep freed memory in the heap: HDF5 allocates (and zero-fills) a buffer per chunk written, the
  // deconvolver large blocks; with glibc's defaults each was a fresh mmap whose first touch page-
  // faulted (perf: 14 % of a netCDF run in page faults). A batch process may keep its heap.
  mallopt(M_MMAP_THRESHOLD, 256 << 20);
  mallopt(M_TRIM_THRESHOLD, 512 << 20);
  heapInHugePages(std::size_t{128} << 20);
  // Least-squares kernel designs kept beside the FFTW wisdom: a second run designs nothing.
  calibration::setKernelCache(
      {calibration::defaultKernelCacheDirectory(), [](const std::string& m) {
         std::fprintf(stderr, "staff calibrate: warning: %s\n", m.c_str());
       }});
  Args args(
      argc, argv, 2,
      {"help", "with-dc", "volts-csv", "quiet", "spectra", "header-comments", "allow-cut-ends"},
      {"config",
       "preset",
       "frame",
       "dc-out",
       "out",
       "sc",
       "rate-hz",
       "tables",
       "spin-period-s",
       "spin-phase0-deg",
       "nkern",
       "nshift",
       "f-cut-hz",
       "format",
       "deflate",
       "from",
       "until",
       "time",
       "wisdom",
       "input-name",
       "max-skipped-fraction"});
  if (args.flag("help")) {
    std::fputs(kHelp, stdout);
    return 0;
  }
  if (args.positionals().size() != 1) throw UsageError("give exactly one FILE");
  const std::string file = args.positionals()[0];
  spacecraftOption(args);  // a bad --sc is a usage error before anything is read
  return args.flag("volts-csv") ? calibrateVolts(argc, argv, args, file)
                                : calibratePackets(argc, argv, args, file);
}

}  // namespace staff::cli
