// calibration.nbr / calibration.hbr <-> CalibrationParams from one table
// (CalibrationOverrides.hpp).
#include "config/CalibrationOverrides.hpp"

#include <type_traits>
#include <utility>

namespace staff::transport {
namespace {

using calibration::CalibrationParams;
using O = v1::CalibrationOverrides;
using LS = v1::LeastSquaresDesignConfig;
using FW = v1::FitWindowConfig;

// One enum's values in both vocabularies: read in one direction, written in the other, so the
// two cannot drift apart (the proto's UNSPECIFIED value is in no table: it keeps the preset).
constexpr std::pair<v1::WindowKind, calibration::WindowKind> kWindows[] = {
    {v1::GAUSSIAN, calibration::WindowKind::kGaussian},
    {v1::TRAPEZOID, calibration::WindowKind::kTrapezoid},
    {v1::ROUNDED_TRAPEZOID, calibration::WindowKind::kRoundedTrapezoid},
    {v1::HANN, calibration::WindowKind::kHann},
    {v1::HAMMING, calibration::WindowKind::kHamming}};
constexpr std::pair<v1::FitModel, calibration::FitModel> kFits[] = {
    {v1::SPIN_TONE, calibration::FitModel::kSpinTone},
    {v1::MEAN, calibration::FitModel::kMean},
    {v1::NONE, calibration::FitModel::kNone}};
constexpr std::pair<v1::FitWeights, calibration::FitWeights> kFitWeights[] = {
    {v1::WINDOW, calibration::FitWeights::kWindow},
    {v1::UNIFORM, calibration::FitWeights::kUniform}};
constexpr std::pair<v1::Interpolation, calibration::Interpolation> kInterpolations[] = {
    {v1::LOG_GAIN_PHASE, calibration::Interpolation::kLogGainPhase},
    {v1::LINEAR_COMPLEX, calibration::Interpolation::kLinearComplex}};
constexpr std::pair<v1::KernelDesign, calibration::KernelDesign> kKernelDesigns[] = {
    {v1::WINDOWED_INVERSE, calibration::KernelDesign::kWindowedInverse},
    {v1::LEAST_SQUARES, calibration::KernelDesign::kLeastSquares}};
constexpr std::pair<v1::ToneTracking, calibration::ToneTracking> kToneTracking[] = {
    {v1::TONE_TRACKING_OFF, calibration::ToneTracking::kOff},
    {v1::SLOPE, calibration::ToneTracking::kSlope}};
constexpr std::pair<FW::Shape, calibration::FitWindowKind> kFitWindowShapes[] = {
    {FW::KERNEL_WINDOW, calibration::FitWindowKind::kKernelWindow},
    {FW::GAUSSIAN, calibration::FitWindowKind::kGaussian},
    {FW::HANN, calibration::FitWindowKind::kHann},
    {FW::BLACKMAN, calibration::FitWindowKind::kBlackman},
    {FW::KAISER, calibration::FitWindowKind::kKaiser}};

template <class P, class L, std::size_t N>
void readEnum(const std::pair<P, L> (&table)[N], P value, L& out) {
  for (const auto& [proto, lib] : table)
    if (proto == value) out = lib;
}
template <class P, class L, std::size_t N>
P writeEnum(const std::pair<P, L> (&table)[N], L value) {
  for (const auto& [proto, lib] : table)
    if (lib == value) return proto;
  return table[0].first;  // every library value is in its table
}

// The enums of CalibrationOverrides: (getter, setter, table, the parameter).
template <class V>
void forEachEnum(V&& v) {
  v(
      &O::window, &O::set_window, kWindows, [](auto& p) -> auto& { return p.window.kind; });
  v(
      &O::fit, &O::set_fit, kFits, [](auto& p) -> auto& { return p.fit; });
  v(
      &O::fit_weights, &O::set_fit_weights, kFitWeights,
      [](auto& p) -> auto& { return p.fitWeights; });
  v(
      &O::interpolation, &O::set_interpolation, kInterpolations,
      [](auto& p) -> auto& { return p.interpolation; });
  v(
      &O::kernel_design, &O::set_kernel_design, kKernelDesigns,
      [](auto& p) -> auto& { return p.kernelDesign; });
  v(
      &O::tone_tracking, &O::set_tone_tracking, kToneTracking,
      [](auto& p) -> auto& { return p.toneTracking; });
}

// The optional scalars of CalibrationOverrides: (has, get, set, the parameter).
template <class V>
void forEachScalar(V&& v) {
  v(
      &O::has_nkern, &O::nkern, &O::set_nkern, [](auto& p) -> auto& { return p.nkern; });
  v(
      &O::has_nshift, &O::nshift, &O::set_nshift, [](auto& p) -> auto& { return p.nshift; });
  v(
      &O::has_gaussian_sigma_fraction, &O::gaussian_sigma_fraction, &O::set_gaussian_sigma_fraction,
      [](auto& p) -> auto& { return p.window.gaussianSigmaFraction; });
  v(
      &O::has_ramp_fraction, &O::ramp_fraction, &O::set_ramp_fraction,
      [](auto& p) -> auto& { return p.window.rampFraction; });
  v(
      &O::has_f_cut_hz, &O::f_cut_hz, &O::set_f_cut_hz, [](auto& p) -> auto& { return p.fCutHz; });
  v(
      &O::has_f_max_hz, &O::f_max_hz, &O::set_f_max_hz, [](auto& p) -> auto& { return p.fMaxHz; });
  v(
      &O::has_min_gain_v_per_nt, &O::min_gain_v_per_nt, &O::set_min_gain_v_per_nt,
      [](auto& p) -> auto& { return p.minGainVPerNt; });
  v(
      &O::has_tone_change_flag_nt, &O::tone_change_flag_nt, &O::set_tone_change_flag_nt,
      [](auto& p) -> auto& { return p.toneChangeFlagNt; });
  v(
      &O::has_tone_tracking_stride, &O::tone_tracking_stride, &O::set_tone_tracking_stride,
      [](auto& p) -> auto& { return p.toneTrackingStride; });
}

// least_squares (written only for KernelDesign::kLeastSquares).
template <class V>
void forEachLeastSquares(V&& v) {
  v(
      &LS::has_pass_band_start_hz, &LS::pass_band_start_hz, &LS::set_pass_band_start_hz,
      [](auto& p) -> auto& { return p.leastSquares.passBandStartHz; });
  v(
      &LS::has_pass_band_end_hz, &LS::pass_band_end_hz, &LS::set_pass_band_end_hz,
      [](auto& p) -> auto& { return p.leastSquares.passBandEndHz; });
  v(
      &LS::has_stop_band_weight, &LS::stop_band_weight, &LS::set_stop_band_weight,
      [](auto& p) -> auto& { return p.leastSquares.stopBandWeight; });
  v(
      &LS::has_transition_weight, &LS::transition_weight, &LS::set_transition_weight,
      [](auto& p) -> auto& { return p.leastSquares.transitionWeight; });
  v(
      &LS::has_grid_density, &LS::grid_density, &LS::set_grid_density,
      [](auto& p) -> auto& { return p.leastSquares.gridDensity; });
}

// A visitor that reads the set scalars of `m` into `p`.
template <class M>
auto scalarReader(const M& m, CalibrationParams& p) {
  return [&m, &p](auto has, auto get, auto, auto field) {
    if ((m.*has)()) field(p) = static_cast<std::remove_reference_t<decltype(field(p))>>((m.*get)());
  };
}
// A visitor that writes every scalar of `p` into `m`.
template <class M>
auto scalarWriter(M* m, const CalibrationParams& p) {
  return [m, &p](auto, auto, auto set, auto field) { (m->*set)(field(p)); };
}

// fit_window: the shape KERNEL_WINDOW resets it; a width is one of two units.
void applyFitWindow(const FW& fw, calibration::FitWindow& w) {
  if (fw.shape() == FW::KERNEL_WINDOW)
    w = calibration::FitWindow{};
  else if (fw.shape() != FW::SHAPE_UNSPECIFIED)
    readEnum(kFitWindowShapes, fw.shape(), w.kind);
  if (fw.has_width_s() || fw.has_width_spin_periods()) {
    w.widthS = fw.has_width_s() ? fw.width_s() : 0.0;
    w.widthSpinPeriods = fw.has_width_spin_periods() ? fw.width_spin_periods() : 0.0;
  }
  if (fw.has_nominal_spin_period_s()) w.nominalSpinPeriodS = fw.nominal_spin_period_s();
  if (fw.has_kaiser_beta()) w.kaiserBeta = fw.kaiser_beta();
}

void fitWindowToProto(const calibration::FitWindow& w, FW* fw) {
  fw->Clear();
  fw->set_shape(writeEnum(kFitWindowShapes, w.kind));
  if (w.kind == calibration::FitWindowKind::kKernelWindow) return;
  if (w.widthSpinPeriods > 0.0)
    fw->set_width_spin_periods(w.widthSpinPeriods);
  else
    fw->set_width_s(w.widthS);
  fw->set_nominal_spin_period_s(w.nominalSpinPeriodS);
  if (w.kind == calibration::FitWindowKind::kKaiser) fw->set_kaiser_beta(w.kaiserBeta);
}

// fit_span: span_s always written (0 too), so that the effective configuration read again gives
// these parameters whatever the preset's span; the rest only for a span in use.
void applyFitSpan(const v1::FitSpanConfig& fs, calibration::FitSpan& s) {
  if (fs.has_span_s()) s.spanS = fs.span_s();
  if (fs.has_step_s()) s.stepS = fs.step_s();
  if (fs.has_kaiser_beta()) s.kaiserBeta = fs.kaiser_beta();
  if (fs.has_change_nt()) s.changeNt = fs.change_nt();
}

void fitSpanToProto(const calibration::FitSpan& s, v1::FitSpanConfig* fs) {
  fs->Clear();
  fs->set_span_s(s.spanS);
  if (!s.enabled()) return;
  fs->set_step_s(s.stepS);
  fs->set_kaiser_beta(s.kaiserBeta);
  fs->set_change_nt(s.changeNt);
}

}  // namespace

void applyCalibrationOverrides(const v1::CalibrationOverrides& o, CalibrationParams& p) {
  forEachScalar(scalarReader(o, p));
  forEachEnum([&](auto get, auto, const auto& table, auto field) {
    readEnum(table, (o.*get)(), field(p));
  });
  forEachLeastSquares(scalarReader(o.least_squares(), p));
  applyFitWindow(o.fit_window(), p.fitWindow);
  applyFitSpan(o.fit_span(), p.fitSpan);
}

void calibrationOverridesToProto(const CalibrationParams& p, v1::CalibrationOverrides* o) {
  forEachScalar(scalarWriter(o, p));
  forEachEnum([&](auto, auto set, const auto& table, auto field) {
    (o->*set)(writeEnum(table, field(p)));
  });
  if (p.kernelDesign == calibration::KernelDesign::kLeastSquares)
    forEachLeastSquares(scalarWriter(o->mutable_least_squares(), p));
  fitWindowToProto(p.fitWindow, o->mutable_fit_window());
  fitSpanToProto(p.fitSpan, o->mutable_fit_span());
}

}  // namespace staff::transport
