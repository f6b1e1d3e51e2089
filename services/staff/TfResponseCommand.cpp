// staff tf-response: the frequency response a configuration's calibration kernels achieve, against
// the 1/alpha they stand for, so that a parameter change can be judged before it is used
// (docs/calibration.md 9). The numbers come from calibration/KernelResponse.
#include <cmath>
#include <cstdio>
#include <numbers>

#include "calibration/KernelResponse.hpp"
#include "calibration/TransferFunctionSet.hpp"
#include "common/Args.hpp"
#include "config/DaemonConfig.hpp"
#include "staff/Commands.hpp"

namespace staff::cli {
namespace {

constexpr const char* kHelp =
    R"(usage: staff tf-response --config CFG --sc N --rate nbr|hbr [options]

Prints the response G(f) of the calibration kernels of spacecraft N at one rate, computed from
their taps, against the transfer function's 1/alpha(f): per SCS component the gain error
100 (|G alpha| - 1) % and the phase error arg(G alpha) deg, the worst of the Nshift kept
positions, at log-spaced frequencies from f_cut to f_max. Before the table, per component: the
worst errors over the pass band, the leakage below f_cut (max |G| there over |G(f_pass)|), the
largest |G alpha| between f_cut and f_pass (1 or less: nothing amplified beyond 1/alpha) and the
white-noise gain sum g^2 beside the caa kernel's for the same tables.

  --config CFG            daemon configuration: tables and calibration parameters
  --sc N                  spacecraft 1..4 (its tables)
  --rate nbr|hbr
  --preset caa|themis|staff  preset (overrides the configuration's; its overrides still apply)
  --f-pass HZ             start of the pass band for the figures (default: the least-squares
                          pass_band_start_hz, or the staff preset's for other designs)
  --points-per-decade N   frequencies in the table (default 10)
)";

double degrees(double rad) {
  return rad * 180.0 / std::numbers::pi;
}

}  // namespace

int tfResponseCommand(int argc, char** argv) {
  Args args(argc, argv, 2, {"help"},
            {"config", "sc", "rate", "preset", "f-pass", "points-per-decade"});
  if (args.flag("help")) {
    std::fputs(kHelp, stdout);
    return 0;
  }
  const auto cfg =
      transport::loadDaemonConfig(args.require("config"), args.option("preset").value_or(""));
  const int sc = static_cast<int>(args.number("sc", 0.0));
  if (sc < 1 || sc > 4) throw UsageError("--sc must be 1..4");
  const std::string rateName = args.require("rate");
  if (rateName != "nbr" && rateName != "hbr") throw UsageError("--rate must be nbr or hbr");
  const core::BitRate rate = rateName == "nbr" ? core::BitRate::kNbr : core::BitRate::kHbr;
  const double fs = static_cast<double>(core::sampleRateHz(rate));
  const int perDecade = static_cast<int>(args.number("points-per-decade", 10.0));
  if (perDecade < 1 || perDecade > 1000) throw UsageError("--points-per-decade must be 1..1000");

  const auto tables = calibration::TransferFunctionSet::load(cfg.transferFunctions, {sc});
  const calibration::CalibrationParams& p = rate == core::BitRate::kNbr ? cfg.nbr : cfg.hbr;
  const calibration::Calibration cal(p, fs, tables.get(sc, rate));
  const calibration::Calibration caa(calibration::CalibrationParams::caa(rate), fs,
                                     tables.get(sc, rate));
  const double fPass = args.number(
      "f-pass", p.kernelDesign == calibration::KernelDesign::kLeastSquares
                    ? p.leastSquares.passBandStartHz
                    : calibration::CalibrationParams::staff(rate).leastSquares.passBandStartHz);
  const double fMax = p.fMaxFor(fs);
  if (!(fPass > p.fCutHz && fPass < fMax))
    throw UsageError("--f-pass must be above f_cut and below f_max");
  const double bandEnd = 0.9 * fMax;

  std::printf(
      "# staff tf-response: spacecraft %d, %s, preset %s, %s kernels, Nkern %d, Nshift %d\n", sc,
      rateName.c_str(), cfg.preset.c_str(),
      std::string(calibration::kernelDesignName(p.kernelDesign)).c_str(), p.nkern, p.nshift);
  std::printf("# parameters: %s\n", p.describe().c_str());
  std::printf("# f_cut %g Hz, pass band figures from f_pass %g Hz to 0.9 f_max = %g Hz\n", p.fCutHz,
              fPass, bandEnd);
  const char* axes[3] = {"x", "y", "z"};
  std::vector<double> freqs;
  for (int i = 0;; ++i) {
    const double f = p.fCutHz * std::pow(10.0, static_cast<double>(i) / perDecade);
    if (f >= fMax) break;
    freqs.push_back(f);
  }
  freqs.push_back(fMax);
  for (int c = 0; c < 3; ++c) {
    double worstGain = 0.0, worstPhase = 0.0;
    for (double f = fPass; f <= bandEnd; f *= 1.0 + 1.0 / (10.0 * perDecade)) {
      const auto e = calibration::responseError(cal, c, f);
      worstGain = std::max(worstGain, std::abs(e.gain));
      worstPhase = std::max(worstPhase, std::abs(e.phaseRad));
    }
    const auto fig = calibration::kernelFigures(cal, c, fPass);
    const auto ref = calibration::kernelFigures(caa, c, fPass);
    std::printf(
        "# %s: pass band worst %.4f %% / %.4f deg; leakage below f_cut %.3f %% of |G(f_pass)|; max "
        "|G alpha| "
        "f_cut..f_pass %.4f; noise gain %.4g nT^2/V^2 (caa kernel %.4g: x%.3f)\n",
        axes[c], 100.0 * worstGain, degrees(worstPhase), 100.0 * fig.leakage, fig.transitionGain,
        fig.noiseGain, ref.noiseGain, fig.noiseGain / ref.noiseGain);
  }
  std::printf(
      "frequency_hz,x_gain_error_pct,x_phase_error_deg,y_gain_error_pct,y_phase_error_deg,"
      "z_gain_error_pct,z_phase_error_deg\n");
  for (double f : freqs) {
    std::printf("%.6g", f);
    for (int c = 0; c < 3; ++c) {
      const auto e = calibration::responseError(cal, c, f);
      std::printf(",%.6g,%.6g", 100.0 * e.gain, degrees(e.phaseRad));
    }
    std::printf("\n");
  }
  return 0;
}

}  // namespace staff::cli
