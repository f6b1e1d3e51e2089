// `staff monitors --out X.nc`.
#include "staff/MonitorsNetcdf.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace staff::cli {
namespace {

using products::Attribute;
using products::AttrValue;
using products::Dim;
using products::ValueType;
using products::VariableSpec;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// Variable ids, in the order define() receives them.
enum Var : std::size_t {
  kDcTime,
  kDcVerdict,
  kDcFgmVectors,
  kDcStaffBPerp,
  kDcFgmBPerp,
  kDcRatio,
  kDcPhaseDiff,
  kBandStart,
  kBandEnd,
  kBandIndex,
  kBandVerdict,
  kBandRatio,
  kBandPhase,
  kBandCoherence,
  kFrequency,
  kCellStart,
  kCellEnd,
  kCellB0,
  kCellPsd,
  kCellPlanarity,
  kCellEllipticity,
  kCellSense,
  kCellThetaKb,
  kCellPhi,
  kCellK,
  kNoiseStart,
  kNoiseEnd,
  kNoiseRate,
  kNoiseBandLow,
  kNoiseBandHigh,
  kNoiseRatio,
  kNoiseFlags,
  kLineTime,
  kLineFrequency,
  kLinePeakRatio,
  kLineWidth,
  kLineComponents,
  kVarCount
};

VariableSpec var(std::string name, ValueType type, std::string recordDim, std::vector<Dim> dims,
                 const std::string& units, const std::string& longName) {
  VariableSpec v;
  v.name = std::move(name);
  v.type = type;
  v.recordDim = std::move(recordDim);
  v.dims = std::move(dims);
  v.chunkRecords = 1024;
  if (!units.empty()) v.attributes.push_back({"units", AttrValue::str(units)});
  v.attributes.push_back({"long_name", AttrValue::str(longName)});
  if (type == ValueType::kDouble) v.attributes.push_back({"_FillValue", AttrValue::f64({kNaN})});
  return v;
}

std::string verdictMeanings(std::size_t n, const char* (*name)(std::size_t)) {
  std::string s;
  for (std::size_t i = 0; i < n; ++i) s += (i ? " " : "") + std::string(name(i));
  return s;
}

const char* dcName(std::size_t i) {
  return monitors::dcVerdictName(static_cast<monitors::DcVerdict>(i));
}
const char* bandName(std::size_t i) {
  return monitors::bandVerdictName(static_cast<monitors::BandVerdict>(i));
}

std::size_t noiseBandCount(const monitors::MonitorStageConfig& c) {
  std::size_t n = 0;
  for (const auto* nc : {&c.noiseNbr, &c.noiseHbr})
    n = std::max(n, (nc->bands.empty() ? monitors::defaultNoiseBands(nc->rate) : nc->bands).size());
  return n;
}

}  // namespace

MonitorsNetcdf::MonitorsNetcdf(const std::string& path, const monitors::MonitorStageConfig& config,
                               std::vector<Attribute> globals)
    : file_(products::openNetcdf(path, 4)),
      bins_(static_cast<std::size_t>(config.spectral.nfft / 2 + 1)),
      noiseBands_(noiseBandCount(config)) {
  const ValueType D = ValueType::kDouble, T = ValueType::kTt2000, U = ValueType::kUInt32;
  const Dim bins{"frequency", bins_}, xyz{"component", 3}, nb{"noise_band", noiseBands_};
  std::vector<VariableSpec> v(kVarCount);
  const std::string tt = "ns since J2000 (TT2000)";
  v[kDcTime] = var("dc_time", T, "dc", {}, tt, "time of the STAFF spin-plane DC estimate");
  v[kDcVerdict] = var("dc_verdict", U, "dc", {}, "", "selection verdict (paper 9.3.2)");
  v[kDcVerdict].attributes.push_back(
      {"flag_meanings", AttrValue::str(verdictMeanings(monitors::kDcVerdictCount, dcName))});
  v[kDcFgmVectors] = var("dc_fgm_vectors", U, "dc", {}, "1", "FGM vectors averaged");
  v[kDcStaffBPerp] = var("dc_staff_b_perp", D, "dc", {}, "nT", "STAFF spin-plane field B_perp");
  v[kDcFgmBPerp] = var("dc_fgm_b_perp", D, "dc", {}, "nT", "FGM spin-plane field B_perp (SR2)");
  v[kDcRatio] = var("dc_ratio", D, "dc", {}, "1", "B_perp STAFF / FGM");
  v[kDcPhaseDiff] = var("dc_phase_difference", D, "dc", {}, "degree", "phase STAFF - FGM, SR2");
  v[kBandStart] = var("band_start", T, "band_interval", {}, tt, "waveform interval start");
  v[kBandEnd] = var("band_end", T, "band_interval", {}, tt, "waveform interval end");
  v[kBandIndex] = var("band_index", U, "band_interval", {}, "", "band (0: ~1 Hz, 1: ~6 Hz)");
  v[kBandVerdict] = var("band_verdict", U, "band_interval", {}, "", "band comparison verdict");
  v[kBandVerdict].attributes.push_back(
      {"flag_meanings", AttrValue::str(verdictMeanings(4, bandName))});
  v[kBandRatio] = var("band_amplitude_ratio", D, "band_interval", {}, "1", "STAFF / FGM");
  v[kBandPhase] = var("band_phase", D, "band_interval", {}, "degree", "STAFF - FGM");
  v[kBandCoherence] = var("band_coherence", D, "band_interval", {}, "1", "coherence");
  v[kFrequency] = var("frequency", D, "", {bins}, "Hz", "centre of the spectral-matrix bin");
  v[kCellStart] = var("cell_start", T, "cell", {}, tt, "time-frequency cell start");
  v[kCellEnd] = var("cell_end", T, "cell", {}, tt, "time-frequency cell end");
  v[kCellB0] = var("cell_b0_sr2", D, "cell", {xyz}, "nT", "mean FGM field in SR2 (NaN: none)");
  v[kCellPsd] = var("psd_trace", D, "cell", {bins}, "nT2 Hz-1", "trace of the spectral matrix");
  v[kCellPlanarity] =
      var("planarity", D, "cell", {bins}, "1", "1 - sqrt(w3/w1) (NaN: not analysed)");
  v[kCellEllipticity] = var("ellipticity", D, "cell", {bins}, "1", "w2/w1, unsigned (see sense)");
  v[kCellSense] = var("sense", U, "cell", {bins}, "", "0 undetermined, 1 right-, 2 left-handed");
  v[kCellThetaKb] = var("theta_kb", D, "cell", {bins}, "degree", "angle(k, B0), [0, 90]");
  v[kCellPhi] = var("phi", D, "cell", {bins}, "degree", "azimuth of k about B0, 0 toward the Sun");
  v[kCellK] = var("k_sr2", D, "cell", {bins, xyz}, "1", "unit wave vector, SR2, k . B0 >= 0");
  v[kNoiseStart] = var("noise_start", T, "noise_interval", {}, tt, "noise interval start");
  v[kNoiseEnd] = var("noise_end", T, "noise_interval", {}, tt, "noise interval end");
  v[kNoiseRate] = var("noise_rate", U, "noise_interval", {}, "", "0 NBR, 1 HBR");
  v[kNoiseBandLow] = var("noise_band_low", D, "noise_interval", {nb}, "Hz", "band lower edge");
  v[kNoiseBandHigh] = var("noise_band_high", D, "noise_interval", {nb}, "Hz", "band upper edge");
  v[kNoiseRatio] = var("noise_ratio", D, "noise_interval", {nb, xyz}, "1",
                       "median PSD / sensitivity curve over the band, per SR2 component");
  v[kNoiseFlags] = var("noise_flags", U, "noise_interval", {nb}, "",
                       "bits: excess x y z (1 2 4), increase x y z (8 16 32)");
  v[kLineTime] = var("line_interval_start", T, "line", {}, tt, "start of the noise interval");
  v[kLineFrequency] = var("line_frequency", D, "line", {}, "Hz", "narrow spectral line");
  v[kLinePeakRatio] = var("line_peak_ratio", D, "line", {}, "1", "peak PSD / running median");
  v[kLineWidth] = var("line_width_bins", U, "line", {}, "1", "bins above the threshold");
  v[kLineComponents] = var("line_components", U, "line", {}, "", "bits x y z (1 2 4)");
  globals.push_back({"title", AttrValue::str("STAFF-SC science monitors (staff monitors)")});
  globals.push_back(
      {"references",
       AttrValue::str("Robert et al. 2014 Sect. 4, 8.2, 9; Santolik, Parrot and Lefeuvre 2003; "
                      "docs/science-monitors.md")});
  file_->define(v, globals);
  std::vector<double> f(bins_);
  const double binHz = config.spectral.sampleRateHz / config.spectral.nfft;
  for (std::size_t k = 0; k < bins_; ++k) f[k] = static_cast<double>(k) * binHz;
  file_->append(kFrequency, f.data(), 1);
}

void MonitorsNetcdf::append(const monitors::MonitorStageOutput& out) {
  auto put = [&](Var id, const auto& value) { file_->append(id, &value, 1); };
  for (const auto& d : out.dc) {
    put(kDcTime, d.time);
    put(kDcVerdict, static_cast<std::uint32_t>(d.verdict));
    put(kDcFgmVectors, static_cast<std::uint32_t>(d.fgmVectors));
    put(kDcStaffBPerp, d.staffBPerpNt);
    put(kDcFgmBPerp, d.fgmBPerpNt);
    put(kDcRatio, d.ratio);
    put(kDcPhaseDiff, d.phaseDifferenceDeg);
  }
  for (const auto& b : out.bands) {
    put(kBandStart, b.intervalStart);
    put(kBandEnd, b.intervalEnd);
    put(kBandIndex, static_cast<std::uint32_t>(b.band));
    put(kBandVerdict, static_cast<std::uint32_t>(b.verdict));
    put(kBandRatio, b.amplitudeRatio);
    put(kBandPhase, b.phaseDeg);
    put(kBandCoherence, b.coherence);
  }
  std::vector<double> psd(bins_), pl(bins_), el(bins_), th(bins_), ph(bins_), k(3 * bins_);
  std::vector<std::uint32_t> sense(bins_);
  for (const auto& c : out.cells) {
    for (std::size_t i = 0; i < bins_; ++i) {
      const bool have = i < c.bins.size();
      const monitors::WaveParameters p = have ? c.bins[i] : monitors::WaveParameters{};
      psd[i] = have ? p.psdTraceNt2PerHz : kNaN;
      const bool a = have && p.analysed;
      pl[i] = a ? p.planarity : kNaN;
      el[i] = a ? std::abs(p.ellipticity) : kNaN;
      th[i] = a ? p.thetaKbDeg : kNaN;
      ph[i] = a ? p.phiDeg : kNaN;
      sense[i] = !a                                               ? 0u
                 : p.sense == monitors::PolarisationSense::kRight ? 1u
                 : p.sense == monitors::PolarisationSense::kLeft  ? 2u
                                                                  : 0u;
      for (int j = 0; j < 3; ++j) k[3 * i + static_cast<std::size_t>(j)] = a ? p.k.v[j] : kNaN;
    }
    put(kCellStart, c.start);
    put(kCellEnd, c.end);
    const double b0[3] = {c.b0Sr2.x(), c.b0Sr2.y(), c.b0Sr2.z()};
    file_->append(kCellB0, b0, 1);
    file_->append(kCellPsd, psd.data(), 1);
    file_->append(kCellPlanarity, pl.data(), 1);
    file_->append(kCellEllipticity, el.data(), 1);
    file_->append(kCellSense, sense.data(), 1);
    file_->append(kCellThetaKb, th.data(), 1);
    file_->append(kCellPhi, ph.data(), 1);
    file_->append(kCellK, k.data(), 1);
  }
  std::vector<double> lo(noiseBands_), hi(noiseBands_), ratio(3 * noiseBands_);
  std::vector<std::uint32_t> flags(noiseBands_);
  for (const auto& n : out.noise) {
    std::fill(lo.begin(), lo.end(), kNaN);
    std::fill(hi.begin(), hi.end(), kNaN);
    std::fill(ratio.begin(), ratio.end(), kNaN);
    std::fill(flags.begin(), flags.end(), 0u);
    for (const auto& b : n.bands) {
      const auto i = static_cast<std::size_t>(b.band);
      if (i >= noiseBands_ || i >= n.bandLimits.size()) continue;
      lo[i] = n.bandLimits[i].lowHz;
      hi[i] = n.bandLimits[i].highHz;
      for (std::size_t j = 0; j < 3; ++j) ratio[3 * i + j] = b.ratio[j];
      flags[i] = b.flags;
    }
    put(kNoiseStart, n.start);
    put(kNoiseEnd, n.end);
    put(kNoiseRate, static_cast<std::uint32_t>(n.rate == core::BitRate::kNbr ? 0 : 1));
    file_->append(kNoiseBandLow, lo.data(), 1);
    file_->append(kNoiseBandHigh, hi.data(), 1);
    file_->append(kNoiseRatio, ratio.data(), 1);
    file_->append(kNoiseFlags, flags.data(), 1);
    for (const auto& l : n.lines) {
      put(kLineTime, n.start);
      put(kLineFrequency, l.frequencyHz);
      put(kLinePeakRatio, l.peakRatio);
      put(kLineWidth, static_cast<std::uint32_t>(l.widthBins));
      put(kLineComponents, static_cast<std::uint32_t>(l.components));
    }
  }
}

void MonitorsNetcdf::close(const monitors::MonitorStage& stage) {
  std::vector<Attribute> more;
  const auto& x = stage.xcal();
  for (std::size_t w = 0; w < x.windows(); ++w) {
    const auto s = x.dcStatistics(w);
    const std::string p = "xcal_window_" + std::to_string(w) + "_";
    more.push_back({p + "s", AttrValue::f64({s.windowS})});
    more.push_back({p + "ratio_mean", AttrValue::f64({s.ratio.count ? s.ratio.mean : kNaN})});
    more.push_back({p + "ratio_sigma", AttrValue::f64({s.ratio.count > 1 ? s.ratio.sigma : kNaN})});
    more.push_back(
        {p + "phase_mean_deg", AttrValue::f64({s.phaseDeg.count ? s.phaseDeg.mean : kNaN})});
    more.push_back({p + "count", AttrValue::i64({static_cast<std::int64_t>(s.ratio.count)})});
  }
  file_->close(more);
}

}  // namespace staff::cli
