// SensitivityCurve: the STAFF-SC noise-equivalent PSD (paper Sect. 4, Fig. 8) as a table in
// config/sensitivity/, its derivation from the ground sensitivity and the analytic instrument
// model, and its reading. The Python quicklook reads the same file (staffql/sensitivity.py).
#pragma once

#include <array>
#include <string>
#include <vector>

#include "core/BitRate.hpp"

namespace staff::monitors {

// The table's columns, one-sided PSD in nT^2/Hz referred to the sensor input.
enum class SensitivityColumn {
  kSensor,  // the ground sensitivity of sensor + preamplifier (no waveform filter, no ADC)
  kNbr,     // what the 25 Hz waveform can resolve: sensor + ADC quantisation through the NBR chain
  kHbr,     // the same at 450 Hz through the HBR chain
};
SensitivityColumn sensitivityColumnFor(core::BitRate rate);

struct SensitivityRow {
  double frequencyHz = 0.0;
  std::array<double, 3> psdNt2PerHz{};  // by SensitivityColumn
};

// (frequency Hz, amplitude pT/sqrt(Hz)) of the ground sensitivity: the Cluster/STAFF search coils'
// published figures (LPP), 0.5 pT/sqrt(Hz) at 10 Hz, 0.05 at 100 Hz, 0.012 at 1 kHz; straight in
// log-log between them, the first slope (f^-1 in amplitude) below 10 Hz and the last above 1 kHz.
// Paper Fig. 8 (green line) gives the curve but no values; docs/science-monitors.md says why these.
inline constexpr std::array<std::array<double, 2>, 3> kSensorAnchorsHzPt = {
    {{10.0, 0.5}, {100.0, 0.05}, {1000.0, 0.012}}};

// Ground sensitivity at f (> 0), nT^2/Hz, from kSensorAnchorsHzPt.
double sensorSensitivityNt2PerHz(double frequencyHz);

// ADC quantisation referred to the input for a waveform rate: the 16-bit converter over 10 V (ICD
// 4: a step q = 10/65535 V) adds white noise of one-sided density q^2 / (6 fs) V^2/Hz, which the
// calibration divides by |alpha(f)|^2 (calibration::instrumentResponse with the rate's nominal
// parameters: coil, 0.3 Hz preamplifier high-pass, 7th-order low-pass at 10 or 180 Hz). It is what
// raises the in-flight floor at and above the filters' cut-offs (paper Sect. 4).
double adcNoiseNt2PerHz(core::BitRate rate, double frequencyHz);

// The table: rows at 100 per decade from 0.01 Hz to 4 kHz (the decades exactly), columns
// kSensor = sensorSensitivityNt2PerHz, kNbr / kHbr = kSensor + adcNoiseNt2PerHz of that rate.
std::vector<SensitivityRow> deriveSensitivityTable();

// Writes the table (CSV, `# ` comments first, header frequency_hz,sensor_nt2_per_hz,
// nbr_nt2_per_hz,hbr_nt2_per_hz; values to 17 significant digits so that reading is exact).
void writeSensitivityTable(const std::string& path, const std::vector<SensitivityRow>& rows);

// The loaded table, read by interpolation linear in log f and log PSD; beyond its ends, the end
// segments' slopes continue. Immutable; may be shared between threads.
class SensitivityCurve {
 public:
  // Throws core::ConfigError naming the file (and line) for a missing file, a bad header or row,
  // non-ascending frequencies or a non-positive value.
  static SensitivityCurve load(const std::string& path);
  explicit SensitivityCurve(std::vector<SensitivityRow> rows, std::string source);

  double psdNt2PerHz(double frequencyHz, SensitivityColumn column) const;
  const std::vector<SensitivityRow>& rows() const { return rows_; }
  const std::string& source() const { return source_; }

 private:
  std::vector<SensitivityRow> rows_;  // ascending frequency, >= 2
  std::string source_;                // file name, for messages
};

}  // namespace staff::monitors
