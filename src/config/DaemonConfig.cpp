// Daemon configuration loading.
#include "config/DaemonConfig.hpp"

#include <google/protobuf/io/tokenizer.h>
#include <google/protobuf/text_format.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <numbers>
#include <sstream>

#include "calibration/Fft.hpp"
#include "config/CalibrationOverrides.hpp"
#include "config/TextFormatLocation.hpp"
#include "core/Error.hpp"

namespace staff::transport {
namespace {

namespace pb = google::protobuf;
using v1::StaffdConfig;

struct Collector : pb::io::ErrorCollector {
  std::string file;
  std::vector<std::string> errors;
  int firstLine = 0, firstColumn = 0;
  void AddError(int line, pb::io::ColumnNumber column, const std::string& message) override {
    if (errors.empty()) {
      firstLine = line + 1;
      firstColumn = column + 1;
    }
    errors.push_back(message);
  }
  void AddWarning(int, pb::io::ColumnNumber, const std::string&) override {}
};

// Where a (nested) field was written, for error messages.
class Locator {
 public:
  Locator(std::string file, const pb::TextFormat::ParseInfoTree* tree)
      : file_(std::move(file)), tree_(tree) {}

  // path: field names from the root, each with an index for repeated fields (-1 otherwise).
  [[noreturn]] void fail(const std::vector<std::pair<std::string, int>>& path,
                         const std::string& problem, const std::string& fix) const {
    const auto [line, column] = textFormatLocation(StaffdConfig::descriptor(), tree_, path);
    throw ConfigFileError(file_, line, column, dotted(path) + ": " + problem, fix);
  }

  // Runs f; a core::ConfigError from a library validate() is re-thrown with the location of the
  // section (or of its field when the library names one that exists in the section).
  template <class F>
  void within(std::vector<std::pair<std::string, int>> section, F&& f) const {
    try {
      f();
    } catch (const core::ConfigError& e) {
      const std::string field = e.field();
      auto path = section;
      const std::string prefix = dotted(section) + ".";
      if (field.starts_with(prefix)) {
        // A nested field the library names in full (inputs[0].curve.secret_key_file): every part.
        std::stringstream rest(field.substr(prefix.size()));
        for (std::string part; std::getline(rest, part, '.');) path.emplace_back(part, -1);
      } else {
        path.emplace_back(
            field.substr(field.rfind('.') == std::string::npos ? 0 : field.rfind('.') + 1), -1);
      }
      fail(path, e.problem() + " [" + field + "]", e.fix());
    }
  }

  static std::string dotted(const std::vector<std::pair<std::string, int>>& path) {
    std::string s;
    for (const auto& [name, index] : path) {
      if (!s.empty()) s += '.';
      s += name;
      if (index >= 0) s += "[" + std::to_string(index) + "]";
    }
    return s;
  }

 private:
  std::string file_;
  const pb::TextFormat::ParseInfoTree* tree_;
};

Eigen::Matrix3d matrixOf(const v1::Matrix3& m, const Eigen::Matrix3d& fallback, const Locator& loc,
                         const std::vector<std::pair<std::string, int>>& path) {
  if (m.m_size() == 0) return fallback;
  if (m.m_size() != 9)
    loc.fail(path, "needs 9 values (row-major 3x3), got " + std::to_string(m.m_size()),
             "write m: [a, b, c, d, e, f, g, h, i]");
  Eigen::Matrix3d r;
  for (int i = 0; i < 9; ++i) {
    if (!std::isfinite(m.m(i)))
      loc.fail(path, "has a value that is not a finite number", "write finite numbers");
    r(i / 3, i % 3) = m.m(i);
  }
  return r;
}

void setMatrix(v1::Matrix3* out, const Eigen::Matrix3d& m) {
  out->clear_m();
  for (int i = 0; i < 9; ++i) out->add_m(m(i / 3, i % 3));
}

// A width given to the kernel window (which has none): the parameters cannot represent it.
void checkFitWindow(const v1::CalibrationOverrides& o, const Locator& loc,
                    const std::string& rate) {
  const auto& fw = o.fit_window();
  if (fw.shape() == v1::FitWindowConfig::KERNEL_WINDOW &&
      (fw.has_width_s() || fw.has_width_spin_periods()))
    loc.fail(
        {{"calibration", -1}, {rate, -1}, {"fit_window", -1}, {"shape", -1}},
        "KERNEL_WINDOW takes no width (it is the calibration window)",
        "remove width_s / width_spin_periods, or write shape: GAUSSIAN, HANN, BLACKMAN or KAISER");
}

// CURVE key paths are relative to the configuration file, like the tables.
std::string resolvePath(const std::string& p, const std::string& baseDir) {
  if (p.empty() || std::filesystem::path(p).is_absolute()) return p;
  return (std::filesystem::path(baseDir) / p).lexically_normal().string();
}
void resolveCurvePaths(v1::CurveConfig* c, const std::string& baseDir) {
  c->set_secret_key_file(resolvePath(c->secret_key_file(), baseDir));
  c->set_allowed_clients(resolvePath(c->allowed_clients(), baseDir));
}

using Path = std::vector<std::pair<std::string, int>>;

// A number of the configuration, its bounds and its messages side by side (Yamcs's Spec): the
// range check of a field and the fix it suggests live with the field's name.
struct Bounded {
  const char* section;
  const char* field;
  double lo, hi;        // inclusive, unless loOpen
  bool loOpen;          // (lo, hi]
  const char* problem;  // "must be ..."
  const char* fix;      // "use ..."
  void check(const Locator& loc, double v) const {
    const bool ok = (loOpen ? v > lo : v >= lo) && v <= hi;
    if (!ok) loc.fail({{section, -1}, {field, -1}}, problem, fix);
  }
};

// The sections of config.proto, each read (fromProto, with its checks: validate) and written back
// into the effective configuration (toProto) by the functions below, in the order of the file.
// ---- inputs
void inputsFromProto(const StaffdConfig& in, const std::string& baseDir, const Locator& loc,
                     DaemonConfig& c, StaffdConfig& eff) {
  for (int i = 0; i < in.inputs_size(); ++i) {
    v1::InputConfig ip = in.inputs(i);
    if (ip.has_curve()) resolveCurvePaths(ip.mutable_curve(), baseDir);
    loc.within({{"inputs", i}}, [&] {
      c.inputs.push_back(ZmqSourceConfig::fromProto(ip, "inputs[" + std::to_string(i) + "]"));
    });
    // toProto
    const ZmqSourceConfig& z = c.inputs.back();
    auto* e = eff.mutable_inputs(i);
    if (ip.has_curve()) *e->mutable_curve() = ip.curve();
    e->set_kind(z.kind == SocketKind::kSub ? v1::InputConfig::SUB : v1::InputConfig::PULL);
    e->set_bind(z.binds());
    e->set_connect(!z.binds());
    e->set_max_message_bytes(static_cast<std::uint64_t>(z.maxMessageBytes));
    e->set_receive_high_water_mark(z.receiveHighWaterMark);
  }
}

// ---- apid_map (empty: the ICD's defaults)
void apidMapFromProto(const StaffdConfig& in, const Locator& loc, DaemonConfig& c) {
  if (in.apid_map_size() == 0) {
    c.apidMap = telemetry::ApidMap::defaults();
    return;
  }
  for (int i = 0; i < in.apid_map_size(); ++i) {
    const auto& a = in.apid_map(i);
    if (a.kind() == v1::PACKET_KIND_UNSPECIFIED)
      loc.fail({{"apid_map", i}, {"kind", -1}}, "kind is missing",
               "write kind: SCIENCE, SUN_PULSE, ATTITUDE or FGM");
    loc.within({{"apid_map", i}}, [&] {
      c.apidMap.set(static_cast<std::uint16_t>(std::min<std::uint32_t>(a.apid(), 65535)),
                    telemetry::ApidEntry{
                        static_cast<std::uint8_t>(std::min<std::uint32_t>(a.spacecraft(), 255)),
                        static_cast<telemetry::PacketKind>(a.kind())});
    });
  }
}
void apidMapToProto(const StaffdConfig& in, const DaemonConfig& c, StaffdConfig& eff) {
  if (in.apid_map_size() > 0) return;  // as written
  std::map<std::uint16_t, telemetry::ApidEntry> sorted(c.apidMap.entries().begin(),
                                                       c.apidMap.entries().end());
  for (const auto& [apid, entry] : sorted) {  // in APID order: the printed configuration is stable
    auto* a = eff.add_apid_map();
    a->set_apid(apid);
    a->set_spacecraft(entry.spacecraft);
    a->set_kind(static_cast<v1::PacketKind>(static_cast<int>(entry.kind)));
  }
}

// ---- tracker
void trackerFromProto(const v1::TrackerConfig& tr, const Locator& loc, DaemonConfig& c) {
  if (tr.has_reorder_window_packets()) c.tracker.reorderWindowPackets = tr.reorder_window_packets();
  if (tr.has_time_tolerance_ns()) c.tracker.timeToleranceNs = tr.time_tolerance_ns();
  if (tr.has_duplicate_history()) c.tracker.duplicateHistory = tr.duplicate_history();
  if (tr.has_time_step_confirm_packets())
    c.tracker.timeStepConfirmPackets = tr.time_step_confirm_packets();
  if (tr.has_reorder_timeout_s()) c.reorderTimeoutS = tr.reorder_timeout_s();
  loc.within({{"tracker", -1}}, [&] { c.tracker.validate(); });
  Bounded{"tracker",        "reorder_timeout_s", 0.0, 600.0, true, "must be in (0, 600]",
          "use 2 (seconds)"}
      .check(loc, c.reorderTimeoutS);
  // Default: the hold timeout and 3 s more (5 s with reorder_timeout_s 2: five one-second
  // packets; docs/operations.md, "End of a pass").
  c.idleFlushS =
      tr.has_idle_flush_s() ? tr.idle_flush_s() : c.reorderTimeoutS + kIdleFlushAfterHoldS;
  // Longer than the hold timeout: a segment is never ended while the re-ordering wait could still
  // complete it (the held packets are released first, at reorder_timeout_s).
  if (!(c.idleFlushS == 0.0 || (c.idleFlushS > c.reorderTimeoutS && c.idleFlushS <= 86400.0))) {
    char limit[32];
    std::snprintf(limit, sizeof limit, "%g", c.reorderTimeoutS);
    loc.fail({{"tracker", -1}, {"idle_flush_s", -1}},
             std::string("must be 0 (never) or more than tracker.reorder_timeout_s (") + limit +
                 ") and at most 86400",
             "use 5 (seconds), a few packet intervals");
  }
}
void trackerToProto(const DaemonConfig& c, v1::TrackerConfig* et) {
  et->set_reorder_window_packets(c.tracker.reorderWindowPackets);
  et->set_time_tolerance_ns(c.tracker.timeToleranceNs);
  et->set_duplicate_history(c.tracker.duplicateHistory);
  et->set_time_step_confirm_packets(c.tracker.timeStepConfirmPackets);
  et->set_reorder_timeout_s(c.reorderTimeoutS);
  et->set_idle_flush_s(c.idleFlushS);
}

// ---- transfer_functions
void transferFunctionsFromProto(const v1::TransferFunctionsConfig& tf, const std::string& baseDir,
                                const Locator& loc, DaemonConfig& c) {
  const std::string dir =
      resolvePath(tf.directory().empty() ? "transfer-functions" : tf.directory(), baseDir);
  c.transferFunctions.directory = dir;
  c.transferFunctions.ftCorr = tf.ft_corr();
  c.transferFunctions.ftCorrMode = tf.ft_corr_mode() == v1::DIVIDE
                                       ? calibration::FtCorrMode::kDivide
                                       : calibration::FtCorrMode::kMultiply;
  c.transferFunctions.sc1FromMean = tf.sc1_from_mean();
  c.transferFunctions.powerLineHz.assign(tf.power_line_hz().begin(), tf.power_line_hz().end());
  if (tf.has_power_line_half_width_hz())
    c.transferFunctions.powerLineHalfWidthHz = tf.power_line_half_width_hz();
  loc.within({{"transfer_functions", -1}}, [&] { c.transferFunctions.validate(); });
  std::error_code
      dirError;  // e.g. a name too long for the file system: the same error, not a throw
  if (!std::filesystem::is_directory(dir, dirError))
    loc.fail(
        {{"transfer_functions", -1}, {"directory", -1}}, "'" + dir + "' is not a directory",
        "give the directory of the sc{N}_{nbr|hbr}_{x|y|z}.csv tables (relative to this file)");
}
void transferFunctionsToProto(const DaemonConfig& c, v1::TransferFunctionsConfig* etf) {
  etf->set_directory(c.transferFunctions.directory);
  etf->set_ft_corr_mode(c.transferFunctions.ftCorrMode == calibration::FtCorrMode::kDivide
                            ? v1::DIVIDE
                            : v1::MULTIPLY);
  etf->set_power_line_half_width_hz(c.transferFunctions.powerLineHalfWidthHz);
}

// ---- calibration: a preset, then the overrides of each rate (CalibrationOverrides.hpp)
void calibrationFromProto(const v1::CalibrationConfig& cal, const std::string& presetOverride,
                          const Locator& loc, DaemonConfig& c) {
  c.preset =
      !presetOverride.empty() ? presetOverride : (cal.preset().empty() ? "caa" : cal.preset());
  loc.within({{"calibration", -1}, {"preset", -1}}, [&] {
    c.nbr = calibration::CalibrationParams::preset(c.preset, core::BitRate::kNbr);
    c.hbr = calibration::CalibrationParams::preset(c.preset, core::BitRate::kHbr);
  });
  checkFitWindow(cal.nbr(), loc, "nbr");
  checkFitWindow(cal.hbr(), loc, "hbr");
  applyCalibrationOverrides(cal.nbr(), c.nbr);
  applyCalibrationOverrides(cal.hbr(), c.hbr);
  loc.within({{"calibration", -1}, {"nbr", -1}}, [&] {
    c.nbr.validate(static_cast<double>(core::sampleRateHz(core::BitRate::kNbr)), "calibration.nbr");
  });
  loc.within({{"calibration", -1}, {"hbr", -1}}, [&] {
    c.hbr.validate(static_cast<double>(core::sampleRateHz(core::BitRate::kHbr)), "calibration.hbr");
  });
  c.gseHighPassHz = cal.gse_high_pass_hz();
  if (c.gseHighPassHz < 0.0 || c.gseHighPassHz >= 6.25)
    loc.fail({{"calibration", -1}, {"gse_high_pass_hz", -1}},
             "must be 0 (off) or in (0, 6.25) Hz (below fs/4 at NBR)", "use 0.6 (paper 5.7) or 0");
}
void calibrationToProto(const DaemonConfig& c, v1::CalibrationConfig* ec) {
  ec->set_preset(c.preset);
  ec->set_gse_high_pass_hz(c.gseHighPassHz);
  calibrationOverridesToProto(c.nbr, ec->mutable_nbr());
  calibrationOverridesToProto(c.hbr, ec->mutable_hbr());
}

// ---- spacecraft (none given: 1..4 with the default frames)
pipeline::PipelineConfig spacecraftFromProto(const v1::SpacecraftConfig& s, int idx,
                                             const Locator& loc, std::vector<int>& seen) {
  auto at = [&](const char* field) { return Path{{"spacecraft", idx}, {field, -1}}; };
  if (s.id() < 1 || s.id() > 4) loc.fail(at("id"), "must be 1..4", "give the spacecraft number");
  if (std::find(seen.begin(), seen.end(), static_cast<int>(s.id())) != seen.end())
    loc.fail(at("id"), "spacecraft " + std::to_string(s.id()) + " is configured twice",
             "keep one entry per spacecraft");
  seen.push_back(static_cast<int>(s.id()));
  pipeline::PipelineConfig p;
  p.spacecraft = static_cast<int>(s.id());
  p.chain.scsToOss = matrixOf(s.scs_to_oss(), p.chain.scsToOss, loc, at("scs_to_oss"));
  p.chain.ossToDss = matrixOf(s.oss_to_dss(), p.chain.ossToDss, loc, at("oss_to_dss"));
  p.chain.dssToBbs = matrixOf(s.dss_to_bbs(), p.chain.dssToBbs, loc, at("dss_to_bbs"));
  p.chain.bbsToSrs = matrixOf(s.bbs_to_srs(), p.chain.bbsToSrs, loc, at("bbs_to_srs"));
  p.chain.phi0Rad = s.phi0_deg() * std::numbers::pi / 180.0;
  if (s.has_pulse_tolerance_deg())
    p.spin.pulseToleranceRad = s.pulse_tolerance_deg() * std::numbers::pi / 180.0;
  loc.within({{"spacecraft", idx}}, [&] { p.validate(); });
  return p;
}
void spacecraftToProto(const pipeline::PipelineConfig& p, double phi0Deg, v1::SpacecraftConfig* e) {
  e->set_id(static_cast<std::uint32_t>(p.spacecraft));
  setMatrix(e->mutable_scs_to_oss(), p.chain.scsToOss);
  setMatrix(e->mutable_oss_to_dss(), p.chain.ossToDss);
  setMatrix(e->mutable_dss_to_bbs(), p.chain.dssToBbs);
  setMatrix(e->mutable_bbs_to_srs(), p.chain.bbsToSrs);
  e->set_phi0_deg(phi0Deg);
  e->set_pulse_tolerance_deg(p.spin.pulseToleranceRad * 180.0 / std::numbers::pi);
}
void spacecraftSection(const StaffdConfig& in, const Locator& loc, DaemonConfig& c,
                       StaffdConfig& eff) {
  eff.clear_spacecraft();
  std::vector<v1::SpacecraftConfig> scs(in.spacecraft().begin(), in.spacecraft().end());
  const bool defaultSpacecraft = scs.empty();
  for (std::uint32_t id = 1; defaultSpacecraft && id <= 4; ++id) scs.emplace_back().set_id(id);
  std::vector<int> seen;
  for (std::size_t i = 0; i < scs.size(); ++i) {
    const int idx = defaultSpacecraft ? -1 : static_cast<int>(i);
    c.spacecraft.push_back(spacecraftFromProto(scs[i], idx, loc, seen));
    spacecraftToProto(c.spacecraft.back(), scs[i].phi0_deg(), eff.add_spacecraft());
  }
}

// ---- output: the socket (PublisherConfig) and what is published how often (OutputSpec)
void outputFromProto(const v1::OutputConfig& out, const std::string& baseDir, const Locator& loc,
                     DaemonConfig& c) {
  v1::OutputConfig o = out;
  if (o.has_curve()) resolveCurvePaths(o.mutable_curve(), baseDir);
  loc.within({{"output", -1}}, [&] { c.publisher = PublisherConfig::fromProto(o); });
  c.outputEndpointSet = !o.endpoint().empty();
  OutputSpec& s = c.output;
  if (o.has_block_seconds()) s.blockSeconds = o.block_seconds();
  Bounded{"output",
          "block_seconds",
          0.02,
          10.0,
          false,
          "must be 0.02..10 (and messages stay below 64 KiB)",
          "use 0.5 (the default)"}
      .check(loc, s.blockSeconds);
  if (o.has_dc_cadence_s()) s.dcCadenceS = o.dc_cadence_s();
  Bounded{
      "output", "dc_cadence_s", 0.04, 3600.0, false, "must be 0.04..3600", "use 1 (the default)"}
      .check(loc, s.dcCadenceS);
  if (o.has_spectra_interval_s()) s.spectraIntervalS = o.spectra_interval_s();
  Bounded{"output",
          "spectra_interval_s",
          0.5,
          3600.0,
          false,
          "must be 0.5..3600",
          "use 4 (the default)"}
      .check(loc, s.spectraIntervalS);
  if (o.has_spectra_nfft()) {
    Bounded{"output",
            "spectra_nfft",
            16,
            65536,
            false,
            "must be 16..65536",
            "leave it out (256 NBR, 1024 HBR)"}
        .check(loc, o.spectra_nfft());
    s.spectraNfftNbr = s.spectraNfftHbr = o.spectra_nfft();
  }
  if (o.has_publish_gse()) s.publishGse = o.publish_gse();
  if (o.has_status_interval_s()) s.statusIntervalS = o.status_interval_s();
  Bounded{"output",           "status_interval_s",  0.05, 60.0, false,
          "must be 0.05..60", "use 1 (the default)"}
      .check(loc, s.statusIntervalS);
}
void outputToProto(const v1::OutputConfig& o, const std::string& baseDir, const DaemonConfig& c,
                   v1::OutputConfig* eo) {
  eo->set_endpoint(c.publisher.endpoint);
  eo->set_block_seconds(c.output.blockSeconds);
  eo->set_dc_cadence_s(c.output.dcCadenceS);
  eo->set_spectra_interval_s(c.output.spectraIntervalS);
  eo->set_publish_gse(c.output.publishGse);
  eo->set_send_high_water_mark(c.publisher.sendHighWaterMark);
  eo->set_queue_messages(static_cast<std::int32_t>(c.publisher.queueCapacity));
  eo->set_queue_bytes(c.publisher.queueBytes);
  eo->set_retained_resend_interval_s(
      static_cast<double>(c.publisher.retainedResendInterval.count()) / 1000.0);
  eo->set_linger_s(static_cast<double>(c.publisher.linger.count()) / 1000.0);
  eo->set_status_interval_s(c.output.statusIntervalS);
  if (o.has_curve()) {
    *eo->mutable_curve() = o.curve();
    resolveCurvePaths(eo->mutable_curve(), baseDir);
  }
}

// ---- metrics and logging
void metricsFromProto(const StaffdConfig& in, const Locator& loc, DaemonConfig& c,
                      StaffdConfig& eff) {
  loc.within({{"metrics", -1}}, [&] { c.metrics = MetricsConfig::fromProto(in.metrics()); });
  c.metricsAddressSet = !in.metrics().address().empty();
  if (c.metrics.address.find(':') == std::string::npos)
    loc.fail({{"metrics", -1}, {"address", -1}}, "'" + c.metrics.address + "' is not HOST:PORT",
             "use 127.0.0.1:9464");
  eff.mutable_metrics()->set_address(c.metrics.address);
  switch (in.logging().level()) {
    case v1::LoggingConfig::DEBUG:
      c.logLevel = LogLevel::kDebug;
      break;
    case v1::LoggingConfig::WARNING:
      c.logLevel = LogLevel::kWarning;
      break;
    case v1::LoggingConfig::ERROR:
      c.logLevel = LogLevel::kError;
      break;
    default:
      c.logLevel = LogLevel::kInfo;
      break;
  }
  c.logJson = in.logging().json();
  eff.mutable_logging()->set_level(in.logging().level() == v1::LoggingConfig::LEVEL_UNSPECIFIED
                                       ? v1::LoggingConfig::INFO
                                       : in.logging().level());
}

// ---- queues. Octet bounds: at least one largest packet (an empty queue takes any one item
// anyway), at most 16 GiB (a typing error, not a plan: the defaults keep staffd under 256 MiB,
// docs/operations.md).
void queuesFromProto(const v1::QueueConfig& q, const Locator& loc, DaemonConfig& c) {
  if (q.has_packets_per_spacecraft()) c.queuePacketsPerSpacecraft = q.packets_per_spacecraft();
  Bounded{"queues",
          "packets_per_spacecraft",
          16,
          1'000'000,
          false,
          "must be 16..1000000",
          "use 4096 (the default)"}
      .check(loc, c.queuePacketsPerSpacecraft);
  constexpr double kMinQueueBytes = 65536, kMaxQueueBytes = 16ull << 30;
  if (q.has_bytes_per_spacecraft()) c.queueBytesPerSpacecraft = q.bytes_per_spacecraft();
  Bounded{"queues",
          "bytes_per_spacecraft",
          kMinQueueBytes,
          kMaxQueueBytes,
          false,
          "must be 65536..17179869184 octets",
          "use 8388608 (8 MiB, the default)"}
      .check(loc, static_cast<double>(c.queueBytesPerSpacecraft));
  if (q.has_ingest_bytes()) c.ingestQueueBytes = q.ingest_bytes();
  Bounded{"queues",
          "ingest_bytes",
          kMinQueueBytes,
          kMaxQueueBytes,
          false,
          "must be 65536..17179869184 octets",
          "use 16777216 (16 MiB, the default)"}
      .check(loc, static_cast<double>(c.ingestQueueBytes));
}
void queuesToProto(const DaemonConfig& c, v1::QueueConfig* eq) {
  eq->set_packets_per_spacecraft(c.queuePacketsPerSpacecraft);
  eq->set_bytes_per_spacecraft(c.queueBytesPerSpacecraft);
  eq->set_ingest_bytes(c.ingestQueueBytes);
}

// ---- journal (no directory: none)
void journalSection(const StaffdConfig& in, const std::string& baseDir, const Locator& loc,
                    DaemonConfig& c, StaffdConfig& eff) {
  if (!in.has_journal()) return;
  v1::JournalConfig j = in.journal();
  j.set_directory(resolvePath(j.directory(), baseDir));
  loc.within({{"journal", -1}}, [&] { c.journal = JournalConfig::fromProto(j); });
  auto* ej = eff.mutable_journal();
  ej->set_directory(c.journal.directory);
  if (!c.journal.enabled()) return;
  ej->set_segment_bytes(c.journal.segmentBytes);
  ej->set_retain_segments(c.journal.retainSegments);
  ej->set_fsync(c.journal.fsync == JournalFsync::kRotate  ? v1::JournalConfig::ROTATE
                : c.journal.fsync == JournalFsync::kNever ? v1::JournalConfig::NEVER
                                                          : v1::JournalConfig::INTERVAL);
  ej->set_fsync_interval_s(c.journal.fsyncIntervalS);
  ej->set_resume_wait_s(c.journal.resumeWaitS);
}

// ---- control (no endpoint: none; docs/operations.md, "Replay control")
void controlSection(const StaffdConfig& in, const std::string& baseDir, const Locator& loc,
                    DaemonConfig& c, StaffdConfig& eff) {
  if (!in.has_control()) return;
  v1::ControlConfig k = in.control();
  if (k.has_curve()) resolveCurvePaths(k.mutable_curve(), baseDir);
  loc.within({{"control", -1}}, [&] { c.control = ControlConfig::fromProto(k); });
  if (c.control.enabled() && c.control.endpoint == c.publisher.endpoint)
    loc.fail({{"control", -1}, {"endpoint", -1}}, "is output.endpoint too",
             "give the control socket a port of its own, e.g. \"tcp://127.0.0.1:5557\"");
  auto* ek = eff.mutable_control();
  ek->set_endpoint(c.control.endpoint);
  if (k.has_curve()) *ek->mutable_curve() = k.curve();
}

// ---- monitors (after output: the DC cadence and the spectra settings feed the monitors)
void monitorsSection(const StaffdConfig& in, const std::string& baseDir, const Locator& loc,
                     DaemonConfig& c, StaffdConfig& eff) {
  loc.within({{"monitors", -1}}, [&] {
    c.monitors = MonitorsConfig::fromProto(
        in.monitors(), baseDir, c.output.dcCadenceS,
        pipeline::SpectraConfig{c.output.spectraIntervalS, c.output.spectraNfftNbr,
                                c.output.spectraNfftHbr,
                                pipeline::SpectraTiling::kFromSegmentStart});
  });
  c.monitors.toProto(eff.mutable_monitors());
}

// ---- fft: planning effort and wisdom file (after spacecraft: every deconvolver gets it)
void fftSection(const v1::FftConfig& f, const std::string& baseDir, DaemonConfig& c,
                StaffdConfig& eff) {
  const std::string w =
      f.wisdom_file() == "off" ? f.wisdom_file() : resolvePath(f.wisdom_file(), baseDir);
  const bool measure = f.effort() == v1::FftConfig::MEASURE;
  c.fftWisdomFile = measure ? calibration::resolveWisdomPath(w) : std::string();
  eff.mutable_fft()->set_effort(measure ? v1::FftConfig::MEASURE : v1::FftConfig::ESTIMATE);
  eff.mutable_fft()->set_wisdom_file(c.fftWisdomFile.empty() ? "off" : c.fftWisdomFile);
  for (auto& p : c.spacecraft)
    p.deconvolver.effort =
        measure ? calibration::FftEffort::kMeasure : calibration::FftEffort::kEstimate;
}

// The sections in the order of config.proto; `eff` (the effective configuration) starts as the
// file and each section writes its defaults and resolved values into it.
DaemonConfig build(const StaffdConfig& in, const std::string& path, const std::string& baseDir,
                   const pb::TextFormat::ParseInfoTree* tree, const std::string& presetOverride) {
  const Locator loc(path, tree);
  DaemonConfig c;
  c.path = path;
  StaffdConfig eff = in;
  inputsFromProto(in, baseDir, loc, c, eff);
  apidMapFromProto(in, loc, c);
  apidMapToProto(in, c, eff);
  trackerFromProto(in.tracker(), loc, c);
  trackerToProto(c, eff.mutable_tracker());
  transferFunctionsFromProto(in.transfer_functions(), baseDir, loc, c);
  transferFunctionsToProto(c, eff.mutable_transfer_functions());
  calibrationFromProto(in.calibration(), presetOverride, loc, c);
  calibrationToProto(c, eff.mutable_calibration());
  spacecraftSection(in, loc, c, eff);
  outputFromProto(in.output(), baseDir, loc, c);
  outputToProto(in.output(), baseDir, c, eff.mutable_output());
  metricsFromProto(in, loc, c, eff);
  queuesFromProto(in.queues(), loc, c);
  queuesToProto(c, eff.mutable_queues());
  journalSection(in, baseDir, loc, c, eff);
  controlSection(in, baseDir, loc, c, eff);
  fftSection(in.fft(), baseDir, c, eff);
  monitorsSection(in, baseDir, loc, c, eff);
  for (auto& p : c.spacecraft) p.gseHighPassHz = c.gseHighPassHz;
  c.effective = eff;
  return c;
}

}  // namespace

namespace {

// The message quotes values from the file: control octets there (a NUL, a newline, an escape
// sequence) are written as \xNN, so that what() is the whole message on one line. A NUL cut it
// short, fix included (found by fuzz_daemon_config, docs/reliability.md).
std::string printable(const std::string& s) {
  std::string out;
  out.reserve(s.size());
  for (const char ch : s) {
    const auto u = static_cast<unsigned char>(ch);
    if (u < 0x20 || u == 0x7F) {
      static constexpr char kHex[] = "0123456789ABCDEF";
      out += "\\x";
      out += kHex[u >> 4];
      out += kHex[u & 0xF];
    } else {
      out += ch;
    }
  }
  return out;
}

}  // namespace

ConfigFileError::ConfigFileError(std::string file, int line, int column, const std::string& problem,
                                 const std::string& fix)
    : std::runtime_error(printable(
          file + (line > 0 ? ":" + std::to_string(line) + ":" + std::to_string(column) : "") +
          ": " + problem + " (fix: " + fix + ")")),
      line_(line) {}

std::vector<int> DaemonConfig::spacecraftIds() const {
  std::vector<int> ids;
  for (const auto& s : spacecraft) ids.push_back(s.spacecraft);
  return ids;
}

DaemonConfig loadDaemonConfig(const std::string& path, const std::string& presetOverride) {
  // A directory or a device reads as an empty file: staffd would start on the defaults.
  std::error_code ec;
  const auto kind = std::filesystem::status(path, ec).type();
  if (kind == std::filesystem::file_type::directory)
    throw ConfigFileError(path, 0, 0, "--config: is a directory, not a configuration file",
                          "give the text-format configuration file, e.g. config/staffd.textproto");
  if (kind == std::filesystem::file_type::character || kind == std::filesystem::file_type::block)
    throw ConfigFileError(path, 0, 0,
                          "--config: is a device (such as /dev/null), not a configuration file",
                          "give the text-format configuration file, e.g. config/staffd.textproto");
  std::ifstream in(path);
  if (!in)
    throw ConfigFileError(path, 0, 0, "cannot read the configuration file",
                          "check the path given to --config");
  std::stringstream ss;
  ss << in.rdbuf();
  StaffdConfig proto;
  pb::TextFormat::Parser parser;
  Collector errors;
  errors.file = path;
  parser.RecordErrorsTo(&errors);
  pb::TextFormat::ParseInfoTree tree;
  parser.WriteLocationsTo(&tree);
  if (!parser.ParseFromString(ss.str(), &proto)) {
    const std::string msg = errors.errors.empty() ? "cannot parse" : errors.errors.front();
    throw ConfigFileError(
        path, errors.firstLine, errors.firstColumn, msg,
        "see proto/staff/v1/config.proto for the fields and docs/operations.md for examples");
  }
  const std::string base = std::filesystem::path(path).parent_path().string();
  return build(proto, path, base.empty() ? "." : base, &tree, presetOverride);
}

DaemonConfig defaultDaemonConfig(const std::string& baseDir) {
  return build(StaffdConfig{}, "(defaults)", baseDir, nullptr, "");
}

std::string effectiveConfigText(const DaemonConfig& config) {
  std::string out;
  pb::TextFormat::Printer printer;
  printer.PrintToString(config.effective, &out);
  return out;
}

}  // namespace staff::transport
