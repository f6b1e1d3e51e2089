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
#include "core/Error.hpp"
#include "config/TextFormatLocation.hpp"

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
  Locator(std::string file, const pb::TextFormat::ParseInfoTree* tree) : file_(std::move(file)), tree_(tree) {}

  // path: field names from the root, each with an index for repeated fields (-1 otherwise).
  [[noreturn]] void fail(const std::vector<std::pair<std::string, int>>& path, const std::string& problem,
                         const std::string& fix) const {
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
        path.emplace_back(field.substr(field.rfind('.') == std::string::npos ? 0 : field.rfind('.') + 1), -1);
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
  if (m.m_size() != 9) loc.fail(path, "needs 9 values (row-major 3x3), got " + std::to_string(m.m_size()),
                                "write m: [a, b, c, d, e, f, g, h, i]");
  Eigen::Matrix3d r;
  for (int i = 0; i < 9; ++i) {
    if (!std::isfinite(m.m(i))) loc.fail(path, "has a value that is not a finite number", "write finite numbers");
    r(i / 3, i % 3) = m.m(i);
  }
  return r;
}

void setMatrix(v1::Matrix3* out, const Eigen::Matrix3d& m) {
  out->clear_m();
  for (int i = 0; i < 9; ++i) out->add_m(m(i / 3, i % 3));
}

void applyOverrides(const v1::CalibrationOverrides& o, calibration::CalibrationParams& p) {
  using namespace calibration;
  if (o.has_nkern()) p.nkern = o.nkern();
  if (o.has_nshift()) p.nshift = o.nshift();
  switch (o.window()) {
    case v1::GAUSSIAN: p.window.kind = WindowKind::kGaussian; break;
    case v1::TRAPEZOID: p.window.kind = WindowKind::kTrapezoid; break;
    case v1::ROUNDED_TRAPEZOID: p.window.kind = WindowKind::kRoundedTrapezoid; break;
    case v1::HANN: p.window.kind = WindowKind::kHann; break;
    case v1::HAMMING: p.window.kind = WindowKind::kHamming; break;
    default: break;
  }
  if (o.has_gaussian_sigma_fraction()) p.window.gaussianSigmaFraction = o.gaussian_sigma_fraction();
  if (o.has_ramp_fraction()) p.window.rampFraction = o.ramp_fraction();
  if (o.has_f_cut_hz()) p.fCutHz = o.f_cut_hz();
  if (o.has_f_max_hz()) p.fMaxHz = o.f_max_hz();
  switch (o.fit()) {
    case v1::SPIN_TONE: p.fit = FitModel::kSpinTone; break;
    case v1::MEAN: p.fit = FitModel::kMean; break;
    case v1::NONE: p.fit = FitModel::kNone; break;
    default: break;
  }
  if (o.fit_weights() == v1::WINDOW) p.fitWeights = FitWeights::kWindow;
  if (o.fit_weights() == v1::UNIFORM) p.fitWeights = FitWeights::kUniform;
  if (o.interpolation() == v1::LOG_GAIN_PHASE) p.interpolation = Interpolation::kLogGainPhase;
  if (o.interpolation() == v1::LINEAR_COMPLEX) p.interpolation = Interpolation::kLinearComplex;
  if (o.has_min_gain_v_per_nt()) p.minGainVPerNt = o.min_gain_v_per_nt();
  if (o.kernel_design() == v1::WINDOWED_INVERSE) p.kernelDesign = KernelDesign::kWindowedInverse;
  if (o.kernel_design() == v1::LEAST_SQUARES) p.kernelDesign = KernelDesign::kLeastSquares;
  const auto& ls = o.least_squares();
  if (ls.has_pass_band_start_hz()) p.leastSquares.passBandStartHz = ls.pass_band_start_hz();
  if (ls.has_pass_band_end_hz()) p.leastSquares.passBandEndHz = ls.pass_band_end_hz();
  if (ls.has_stop_band_weight()) p.leastSquares.stopBandWeight = ls.stop_band_weight();
  if (ls.has_transition_weight()) p.leastSquares.transitionWeight = ls.transition_weight();
  if (ls.has_grid_density()) p.leastSquares.gridDensity = ls.grid_density();
  const auto& fw = o.fit_window();
  switch (fw.shape()) {
    case v1::FitWindowConfig::KERNEL_WINDOW:
      p.fitWindow = FitWindow{};
      break;
    case v1::FitWindowConfig::GAUSSIAN:
      p.fitWindow.kind = FitWindowKind::kGaussian;
      break;
    case v1::FitWindowConfig::BLACKMAN:
      p.fitWindow.kind = FitWindowKind::kBlackman;
      break;
    case v1::FitWindowConfig::HANN:
      p.fitWindow.kind = FitWindowKind::kHann;
      break;
    case v1::FitWindowConfig::KAISER:
      p.fitWindow.kind = FitWindowKind::kKaiser;
      break;
    default:
      break;
  }
  if (fw.has_width_s() || fw.has_width_spin_periods()) {
    p.fitWindow.widthS = fw.has_width_s() ? fw.width_s() : 0.0;
    p.fitWindow.widthSpinPeriods = fw.has_width_spin_periods() ? fw.width_spin_periods() : 0.0;
  }
  if (fw.has_nominal_spin_period_s()) p.fitWindow.nominalSpinPeriodS = fw.nominal_spin_period_s();
  if (fw.has_kaiser_beta()) p.fitWindow.kaiserBeta = fw.kaiser_beta();
  if (o.tone_tracking() == v1::TONE_TRACKING_OFF) p.toneTracking = ToneTracking::kOff;
  if (o.tone_tracking() == v1::SLOPE) p.toneTracking = ToneTracking::kSlope;
  if (o.has_tone_change_flag_nt()) p.toneChangeFlagNt = o.tone_change_flag_nt();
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

void fillOverrides(const calibration::CalibrationParams& p, v1::CalibrationOverrides* o) {
  using namespace calibration;
  o->set_nkern(p.nkern);
  o->set_nshift(p.nshift);
  static const v1::WindowKind kinds[] = {v1::GAUSSIAN, v1::TRAPEZOID, v1::ROUNDED_TRAPEZOID, v1::HANN, v1::HAMMING};
  o->set_window(kinds[static_cast<int>(p.window.kind)]);
  o->set_gaussian_sigma_fraction(p.window.gaussianSigmaFraction);
  o->set_ramp_fraction(p.window.rampFraction);
  o->set_f_cut_hz(p.fCutHz);
  o->set_f_max_hz(p.fMaxHz);
  o->set_fit(p.fit == FitModel::kSpinTone ? v1::SPIN_TONE : p.fit == FitModel::kMean ? v1::MEAN : v1::NONE);
  o->set_fit_weights(p.fitWeights == FitWeights::kWindow ? v1::WINDOW : v1::UNIFORM);
  o->set_interpolation(p.interpolation == Interpolation::kLogGainPhase ? v1::LOG_GAIN_PHASE : v1::LINEAR_COMPLEX);
  o->set_min_gain_v_per_nt(p.minGainVPerNt);
  o->set_kernel_design(p.kernelDesign == KernelDesign::kLeastSquares ? v1::LEAST_SQUARES
                                                                     : v1::WINDOWED_INVERSE);
  o->set_tone_tracking(p.toneTracking == ToneTracking::kSlope ? v1::SLOPE : v1::TONE_TRACKING_OFF);
  o->set_tone_change_flag_nt(p.toneChangeFlagNt);
  if (p.kernelDesign == KernelDesign::kLeastSquares) {
    auto* ls = o->mutable_least_squares();
    ls->set_pass_band_start_hz(p.leastSquares.passBandStartHz);
    ls->set_pass_band_end_hz(p.leastSquares.passBandEndHz);
    ls->set_stop_band_weight(p.leastSquares.stopBandWeight);
    ls->set_transition_weight(p.leastSquares.transitionWeight);
    ls->set_grid_density(p.leastSquares.gridDensity);
  }
  auto* fw = o->mutable_fit_window();
  fw->Clear();
  static const v1::FitWindowConfig::Shape shapes[] = {
      v1::FitWindowConfig::KERNEL_WINDOW, v1::FitWindowConfig::GAUSSIAN, v1::FitWindowConfig::HANN,
      v1::FitWindowConfig::BLACKMAN, v1::FitWindowConfig::KAISER};
  fw->set_shape(shapes[static_cast<int>(p.fitWindow.kind)]);
  if (p.fitWindow.kind != FitWindowKind::kKernelWindow) {
    if (p.fitWindow.widthSpinPeriods > 0.0)
      fw->set_width_spin_periods(p.fitWindow.widthSpinPeriods);
    else
      fw->set_width_s(p.fitWindow.widthS);
    fw->set_nominal_spin_period_s(p.fitWindow.nominalSpinPeriodS);
    if (p.fitWindow.kind == FitWindowKind::kKaiser) fw->set_kaiser_beta(p.fitWindow.kaiserBeta);
  }
}

// CURVE key paths are relative to the configuration file, like the tables.
void resolveCurvePaths(v1::CurveConfig* c, const std::string& baseDir) {
  auto resolve = [&](const std::string& p) {
    if (p.empty() || std::filesystem::path(p).is_absolute()) return p;
    return (std::filesystem::path(baseDir) / p).lexically_normal().string();
  };
  c->set_secret_key_file(resolve(c->secret_key_file()));
  c->set_allowed_clients(resolve(c->allowed_clients()));
}

DaemonConfig build(const StaffdConfig& in, const std::string& path, const std::string& baseDir,
                   const pb::TextFormat::ParseInfoTree* tree, const std::string& presetOverride) {
  const Locator loc(path, tree);
  DaemonConfig c;
  c.path = path;
  StaffdConfig eff = in;

  for (int i = 0; i < in.inputs_size(); ++i) {
    v1::InputConfig ip = in.inputs(i);
    if (ip.has_curve()) resolveCurvePaths(ip.mutable_curve(), baseDir);
    loc.within({{"inputs", i}}, [&] {
      c.inputs.push_back(ZmqSourceConfig::fromProto(ip, "inputs[" + std::to_string(i) + "]"));
    });
    const ZmqSourceConfig& z = c.inputs.back();
    auto* e = eff.mutable_inputs(i);
    if (ip.has_curve()) *e->mutable_curve() = ip.curve();
    e->set_kind(z.kind == SocketKind::kSub ? v1::InputConfig::SUB : v1::InputConfig::PULL);
    e->set_bind(z.binds());
    e->set_connect(!z.binds());
    e->set_max_message_bytes(static_cast<std::uint64_t>(z.maxMessageBytes));
    e->set_receive_high_water_mark(z.receiveHighWaterMark);
  }

  if (in.apid_map_size() == 0) {
    c.apidMap = telemetry::ApidMap::defaults();
    std::map<std::uint16_t, telemetry::ApidEntry> sorted(c.apidMap.entries().begin(), c.apidMap.entries().end());
    for (const auto& [apid, entry] : sorted) {  // in APID order: the printed configuration is stable
      auto* a = eff.add_apid_map();
      a->set_apid(apid);
      a->set_spacecraft(entry.spacecraft);
      a->set_kind(static_cast<v1::PacketKind>(static_cast<int>(entry.kind)));
    }
  } else {
    for (int i = 0; i < in.apid_map_size(); ++i) {
      const auto& a = in.apid_map(i);
      if (a.kind() == v1::PACKET_KIND_UNSPECIFIED)
        loc.fail({{"apid_map", i}, {"kind", -1}}, "kind is missing",
                 "write kind: SCIENCE, SUN_PULSE, ATTITUDE or FGM");
      loc.within({{"apid_map", i}}, [&] {
        c.apidMap.set(static_cast<std::uint16_t>(std::min<std::uint32_t>(a.apid(), 65535)),
                      telemetry::ApidEntry{static_cast<std::uint8_t>(std::min<std::uint32_t>(a.spacecraft(), 255)),
                                           static_cast<telemetry::PacketKind>(a.kind())});
      });
    }
  }

  const auto& tr = in.tracker();
  if (tr.has_reorder_window_packets()) c.tracker.reorderWindowPackets = tr.reorder_window_packets();
  if (tr.has_time_tolerance_ns()) c.tracker.timeToleranceNs = tr.time_tolerance_ns();
  if (tr.has_duplicate_history()) c.tracker.duplicateHistory = tr.duplicate_history();
  if (tr.has_time_step_confirm_packets())
    c.tracker.timeStepConfirmPackets = tr.time_step_confirm_packets();
  if (tr.has_reorder_timeout_s()) c.reorderTimeoutS = tr.reorder_timeout_s();
  loc.within({{"tracker", -1}}, [&] { c.tracker.validate(); });
  if (!(c.reorderTimeoutS > 0.0 && c.reorderTimeoutS <= 600.0))
    loc.fail({{"tracker", -1}, {"reorder_timeout_s", -1}}, "must be in (0, 600]", "use 2 (seconds)");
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
  auto* et = eff.mutable_tracker();
  et->set_reorder_window_packets(c.tracker.reorderWindowPackets);
  et->set_time_tolerance_ns(c.tracker.timeToleranceNs);
  et->set_duplicate_history(c.tracker.duplicateHistory);
  et->set_time_step_confirm_packets(c.tracker.timeStepConfirmPackets);
  et->set_reorder_timeout_s(c.reorderTimeoutS);
  et->set_idle_flush_s(c.idleFlushS);

  const auto& tf = in.transfer_functions();
  std::string dir = tf.directory().empty() ? "transfer-functions" : tf.directory();
  if (!std::filesystem::path(dir).is_absolute()) dir = (std::filesystem::path(baseDir) / dir).lexically_normal().string();
  c.transferFunctions.directory = dir;
  c.transferFunctions.ftCorr = tf.ft_corr();
  c.transferFunctions.ftCorrMode = tf.ft_corr_mode() == v1::DIVIDE ? calibration::FtCorrMode::kDivide
                                                                   : calibration::FtCorrMode::kMultiply;
  c.transferFunctions.sc1FromMean = tf.sc1_from_mean();
  c.transferFunctions.powerLineHz.assign(tf.power_line_hz().begin(), tf.power_line_hz().end());
  if (tf.has_power_line_half_width_hz()) c.transferFunctions.powerLineHalfWidthHz = tf.power_line_half_width_hz();
  loc.within({{"transfer_functions", -1}}, [&] { c.transferFunctions.validate(); });
  std::error_code dirError;  // e.g. a name too long for the file system: the same error, not a throw
  if (!std::filesystem::is_directory(dir, dirError))
    loc.fail({{"transfer_functions", -1}, {"directory", -1}}, "'" + dir + "' is not a directory",
             "give the directory of the sc{N}_{nbr|hbr}_{x|y|z}.csv tables (relative to this file)");
  auto* etf = eff.mutable_transfer_functions();
  etf->set_directory(dir);
  etf->set_ft_corr_mode(tf.ft_corr_mode() == v1::DIVIDE ? v1::DIVIDE : v1::MULTIPLY);
  etf->set_power_line_half_width_hz(c.transferFunctions.powerLineHalfWidthHz);

  const auto& cal = in.calibration();
  c.preset = !presetOverride.empty() ? presetOverride : (cal.preset().empty() ? "caa" : cal.preset());
  loc.within({{"calibration", -1}, {"preset", -1}}, [&] {
    c.nbr = calibration::CalibrationParams::preset(c.preset, core::BitRate::kNbr);
    c.hbr = calibration::CalibrationParams::preset(c.preset, core::BitRate::kHbr);
  });
  checkFitWindow(cal.nbr(), loc, "nbr");
  checkFitWindow(cal.hbr(), loc, "hbr");
  applyOverrides(cal.nbr(), c.nbr);
  applyOverrides(cal.hbr(), c.hbr);
  loc.within({{"calibration", -1}, {"nbr", -1}}, [&] { c.nbr.validate(25.0, "calibration.nbr"); });
  loc.within({{"calibration", -1}, {"hbr", -1}}, [&] { c.hbr.validate(450.0, "calibration.hbr"); });
  c.gseHighPassHz = cal.gse_high_pass_hz();
  if (c.gseHighPassHz < 0.0 || c.gseHighPassHz >= 6.25)
    loc.fail({{"calibration", -1}, {"gse_high_pass_hz", -1}}, "must be 0 (off) or in (0, 6.25) Hz (below fs/4 at NBR)",
             "use 0.6 (paper 5.7) or 0");
  auto* ec = eff.mutable_calibration();
  ec->set_preset(c.preset);
  ec->set_gse_high_pass_hz(c.gseHighPassHz);
  fillOverrides(c.nbr, ec->mutable_nbr());
  fillOverrides(c.hbr, ec->mutable_hbr());

  eff.clear_spacecraft();
  std::vector<v1::SpacecraftConfig> scs(in.spacecraft().begin(), in.spacecraft().end());
  const bool defaultSpacecraft = scs.empty();
  if (defaultSpacecraft) {
    for (std::uint32_t id = 1; id <= 4; ++id) {
      v1::SpacecraftConfig s;
      s.set_id(id);
      scs.push_back(s);
    }
  }
  std::vector<int> seen;
  for (std::size_t i = 0; i < scs.size(); ++i) {
    const auto& s = scs[i];
    const int idx = defaultSpacecraft ? -1 : static_cast<int>(i);
    auto at = [&](const char* field) {
      return std::vector<std::pair<std::string, int>>{{"spacecraft", idx}, {field, -1}};
    };
    if (s.id() < 1 || s.id() > 4) loc.fail(at("id"), "must be 1..4", "give the spacecraft number");
    if (std::find(seen.begin(), seen.end(), static_cast<int>(s.id())) != seen.end())
      loc.fail(at("id"), "spacecraft " + std::to_string(s.id()) + " is configured twice", "keep one entry per spacecraft");
    seen.push_back(static_cast<int>(s.id()));
    pipeline::PipelineConfig p;
    p.spacecraft = static_cast<int>(s.id());
    p.chain.scsToOss = matrixOf(s.scs_to_oss(), p.chain.scsToOss, loc, at("scs_to_oss"));
    p.chain.ossToDss = matrixOf(s.oss_to_dss(), p.chain.ossToDss, loc, at("oss_to_dss"));
    p.chain.dssToBbs = matrixOf(s.dss_to_bbs(), p.chain.dssToBbs, loc, at("dss_to_bbs"));
    p.chain.bbsToSrs = matrixOf(s.bbs_to_srs(), p.chain.bbsToSrs, loc, at("bbs_to_srs"));
    p.chain.phi0Rad = s.phi0_deg() * std::numbers::pi / 180.0;
    if (s.has_pulse_tolerance_deg()) p.spin.pulseToleranceRad = s.pulse_tolerance_deg() * std::numbers::pi / 180.0;
    loc.within({{"spacecraft", idx}}, [&] { p.validate(); });
    c.spacecraft.push_back(p);
    v1::SpacecraftConfig* e = eff.add_spacecraft();
    e->set_id(s.id());
    setMatrix(e->mutable_scs_to_oss(), p.chain.scsToOss);
    setMatrix(e->mutable_oss_to_dss(), p.chain.ossToDss);
    setMatrix(e->mutable_dss_to_bbs(), p.chain.dssToBbs);
    setMatrix(e->mutable_bbs_to_srs(), p.chain.bbsToSrs);
    e->set_phi0_deg(s.phi0_deg());
    e->set_pulse_tolerance_deg(p.spin.pulseToleranceRad * 180.0 / std::numbers::pi);
  }

  v1::OutputConfig o = in.output();
  if (o.has_curve()) resolveCurvePaths(o.mutable_curve(), baseDir);
  loc.within({{"output", -1}}, [&] { c.publisher = PublisherConfig::fromProto(o); });
  c.outputEndpointSet = !o.endpoint().empty();
  if (o.has_block_seconds()) c.output.blockSeconds = o.block_seconds();
  if (!(c.output.blockSeconds >= 0.02 && c.output.blockSeconds <= 10.0))
    loc.fail({{"output", -1}, {"block_seconds", -1}}, "must be 0.02..10 (and messages stay below 64 KiB)",
             "use 0.5 (the default)");
  if (o.has_dc_cadence_s()) c.output.dcCadenceS = o.dc_cadence_s();
  if (!(c.output.dcCadenceS >= 0.04 && c.output.dcCadenceS <= 3600.0))
    loc.fail({{"output", -1}, {"dc_cadence_s", -1}}, "must be 0.04..3600", "use 1 (the default)");
  if (o.has_spectra_interval_s()) c.output.spectraIntervalS = o.spectra_interval_s();
  if (!(c.output.spectraIntervalS >= 0.5 && c.output.spectraIntervalS <= 3600.0))
    loc.fail({{"output", -1}, {"spectra_interval_s", -1}}, "must be 0.5..3600", "use 4 (the default)");
  if (o.has_spectra_nfft()) {
    if (o.spectra_nfft() < 16 || o.spectra_nfft() > 65536)
      loc.fail({{"output", -1}, {"spectra_nfft", -1}}, "must be 16..65536", "leave it out (256 NBR, 1024 HBR)");
    c.output.spectraNfftNbr = c.output.spectraNfftHbr = o.spectra_nfft();
  }
  if (o.has_publish_gse()) c.output.publishGse = o.publish_gse();
  if (o.has_status_interval_s()) c.output.statusIntervalS = o.status_interval_s();
  if (!(c.output.statusIntervalS >= 0.05 && c.output.statusIntervalS <= 60))
    loc.fail({{"output", -1}, {"status_interval_s", -1}}, "must be 0.05..60", "use 1 (the default)");
  auto* eo = eff.mutable_output();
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
  if (o.has_curve()) *eo->mutable_curve() = o.curve();

  loc.within({{"metrics", -1}}, [&] { c.metrics = MetricsConfig::fromProto(in.metrics()); });
  c.metricsAddressSet = !in.metrics().address().empty();
  if (c.metrics.address.find(':') == std::string::npos)
    loc.fail({{"metrics", -1}, {"address", -1}}, "'" + c.metrics.address + "' is not HOST:PORT", "use 127.0.0.1:9464");
  eff.mutable_metrics()->set_address(c.metrics.address);

  switch (in.logging().level()) {
    case v1::LoggingConfig::DEBUG: c.logLevel = LogLevel::kDebug; break;
    case v1::LoggingConfig::WARNING: c.logLevel = LogLevel::kWarning; break;
    case v1::LoggingConfig::ERROR: c.logLevel = LogLevel::kError; break;
    default: c.logLevel = LogLevel::kInfo; break;
  }
  c.logJson = in.logging().json();
  eff.mutable_logging()->set_level(in.logging().level() == v1::LoggingConfig::LEVEL_UNSPECIFIED
                                       ? v1::LoggingConfig::INFO
                                       : in.logging().level());
  if (in.queues().has_packets_per_spacecraft()) c.queuePacketsPerSpacecraft = in.queues().packets_per_spacecraft();
  if (c.queuePacketsPerSpacecraft < 16 || c.queuePacketsPerSpacecraft > 1'000'000)
    loc.fail({{"queues", -1}, {"packets_per_spacecraft", -1}}, "must be 16..1000000", "use 4096 (the default)");
  eff.mutable_queues()->set_packets_per_spacecraft(c.queuePacketsPerSpacecraft);
  // Octet bounds: at least one largest packet (an empty queue takes any one item anyway), at most
  // 16 GiB (a typing error, not a plan: the defaults keep staffd under 256 MiB,
  // docs/operations.md).
  constexpr std::uint64_t kMinQueueBytes = 65536, kMaxQueueBytes = 16ull << 30;
  if (in.queues().has_bytes_per_spacecraft())
    c.queueBytesPerSpacecraft = in.queues().bytes_per_spacecraft();
  if (c.queueBytesPerSpacecraft < kMinQueueBytes || c.queueBytesPerSpacecraft > kMaxQueueBytes)
    loc.fail({{"queues", -1}, {"bytes_per_spacecraft", -1}}, "must be 65536..17179869184 octets",
             "use 8388608 (8 MiB, the default)");
  if (in.queues().has_ingest_bytes()) c.ingestQueueBytes = in.queues().ingest_bytes();
  if (c.ingestQueueBytes < kMinQueueBytes || c.ingestQueueBytes > kMaxQueueBytes)
    loc.fail({{"queues", -1}, {"ingest_bytes", -1}}, "must be 65536..17179869184 octets",
             "use 16777216 (16 MiB, the default)");
  eff.mutable_queues()->set_bytes_per_spacecraft(c.queueBytesPerSpacecraft);
  eff.mutable_queues()->set_ingest_bytes(c.ingestQueueBytes);

  if (in.has_journal()) {
    v1::JournalConfig j = in.journal();
    if (!j.directory().empty() && !std::filesystem::path(j.directory()).is_absolute())
      j.set_directory((std::filesystem::path(baseDir) / j.directory()).lexically_normal().string());
    loc.within({{"journal", -1}}, [&] { c.journal = JournalConfig::fromProto(j); });
    auto* ej = eff.mutable_journal();
    ej->set_directory(c.journal.directory);
    if (c.journal.enabled()) {
      ej->set_segment_bytes(c.journal.segmentBytes);
      ej->set_retain_segments(c.journal.retainSegments);
      ej->set_fsync(c.journal.fsync == JournalFsync::kRotate  ? v1::JournalConfig::ROTATE
                    : c.journal.fsync == JournalFsync::kNever ? v1::JournalConfig::NEVER
                                                              : v1::JournalConfig::INTERVAL);
      ej->set_fsync_interval_s(c.journal.fsyncIntervalS);
      ej->set_resume_wait_s(c.journal.resumeWaitS);
    }
  }

  {
    std::string w = in.fft().wisdom_file();
    if (!w.empty() && w != "off" && !std::filesystem::path(w).is_absolute())
      w = (std::filesystem::path(baseDir) / w).lexically_normal().string();
    const bool measure = in.fft().effort() == v1::FftConfig::MEASURE;
    c.fftWisdomFile = measure ? calibration::resolveWisdomPath(w) : std::string();
    eff.mutable_fft()->set_effort(measure ? v1::FftConfig::MEASURE : v1::FftConfig::ESTIMATE);
    eff.mutable_fft()->set_wisdom_file(c.fftWisdomFile.empty() ? "off" : c.fftWisdomFile);
    for (auto& p : c.spacecraft)
      p.deconvolver.effort = measure ? calibration::FftEffort::kMeasure : calibration::FftEffort::kEstimate;
  }

  loc.within({{"monitors", -1}}, [&] {
    c.monitors = MonitorsConfig::fromProto(
        in.monitors(), baseDir, c.output.dcCadenceS,
        pipeline::SpectraConfig{c.output.spectraIntervalS, c.output.spectraNfftNbr,
                                c.output.spectraNfftHbr,
                                pipeline::SpectraTiling::kFromSegmentStart});
  });
  c.monitors.toProto(eff.mutable_monitors());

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
    : std::runtime_error(printable(file + (line > 0 ? ":" + std::to_string(line) + ":" + std::to_string(column) : "") +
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
    throw ConfigFileError(path, 0, 0, "--config: is a device (such as /dev/null), not a configuration file",
                          "give the text-format configuration file, e.g. config/staffd.textproto");
  std::ifstream in(path);
  if (!in) throw ConfigFileError(path, 0, 0, "cannot read the configuration file", "check the path given to --config");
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
    throw ConfigFileError(path, errors.firstLine, errors.firstColumn, msg,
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
