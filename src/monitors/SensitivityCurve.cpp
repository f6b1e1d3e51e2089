// SensitivityCurve: derivation, writing and reading of the sensitivity table.
#include "monitors/SensitivityCurve.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>

#include "calibration/InstrumentModel.hpp"
#include "core/Error.hpp"

namespace staff::monitors {

namespace {
constexpr const char* kHeader = "frequency_hz,sensor_nt2_per_hz,nbr_nt2_per_hz,hbr_nt2_per_hz";

double anchorLog(std::size_t i, std::size_t part) {
  return std::log10(kSensorAnchorsHzPt[i][part]);
}
}  // namespace

SensitivityColumn sensitivityColumnFor(core::BitRate rate) {
  return rate == core::BitRate::kNbr ? SensitivityColumn::kNbr : SensitivityColumn::kHbr;
}

double sensorSensitivityNt2PerHz(double frequencyHz) {
  const double x = std::log10(frequencyHz);
  constexpr std::size_t n = kSensorAnchorsHzPt.size();
  // Piecewise linear in log-log; the end segments continue beyond the first and last anchors.
  std::size_t i = 0;
  while (i + 2 < n && x > anchorLog(i + 1, 0)) ++i;
  const double slope =
      (anchorLog(i + 1, 1) - anchorLog(i, 1)) / (anchorLog(i + 1, 0) - anchorLog(i, 0));
  const double logPt = anchorLog(i, 1) + slope * (x - anchorLog(i, 0));
  const double nt = std::pow(10.0, logPt) * 1e-3;  // 1 pT = 1e-3 nT
  return nt * nt;
}

double adcNoiseNt2PerHz(core::BitRate rate, double frequencyHz) {
  const double q = 10.0 / 65535.0;  // volts per count (ICD 4)
  const double fs = static_cast<double>(core::sampleRateHz(rate));
  const double v2 = q * q / (6.0 * fs);  // one-sided: 2 (q^2 / 12) / fs
  const double gain = std::abs(calibration::instrumentResponse(
      calibration::InstrumentModelParams::nominal(rate), frequencyHz));
  return v2 / (gain * gain);
}

std::vector<SensitivityRow> deriveSensitivityTable() {
  std::vector<SensitivityRow> rows;
  constexpr int kPerDecade = 100;
  const double decades[] = {0.01, 0.1, 1.0, 10.0, 100.0, 1000.0};
  for (double d : decades) {
    for (int j = 0; j < kPerDecade; ++j) {
      const double f = j == 0 ? d : d * std::pow(10.0, static_cast<double>(j) / kPerDecade);
      if (f > 4000.0) break;
      SensitivityRow r;
      r.frequencyHz = f;
      const double sensor = sensorSensitivityNt2PerHz(f);
      r.psdNt2PerHz[static_cast<int>(SensitivityColumn::kSensor)] = sensor;
      r.psdNt2PerHz[static_cast<int>(SensitivityColumn::kNbr)] =
          sensor + adcNoiseNt2PerHz(core::BitRate::kNbr, f);
      r.psdNt2PerHz[static_cast<int>(SensitivityColumn::kHbr)] =
          sensor + adcNoiseNt2PerHz(core::BitRate::kHbr, f);
      rows.push_back(r);
    }
  }
  SensitivityRow last;  // 4 kHz, the top of the search coils' range (paper Sect. 2)
  last.frequencyHz = 4000.0;
  last.psdNt2PerHz = {
      sensorSensitivityNt2PerHz(4000.0),
      sensorSensitivityNt2PerHz(4000.0) + adcNoiseNt2PerHz(core::BitRate::kNbr, 4000.0),
      sensorSensitivityNt2PerHz(4000.0) + adcNoiseNt2PerHz(core::BitRate::kHbr, 4000.0)};
  rows.push_back(last);
  return rows;
}

void writeSensitivityTable(const std::string& path, const std::vector<SensitivityRow>& rows) {
  std::ofstream out(path);
  if (!out)
    throw core::ConfigError(path, "cannot be written", "check the directory and permissions");
  out << "# STAFF-SC sensitivity: noise-equivalent magnetic PSD referred to the sensor, nT^2/Hz, "
         "one-sided.\n"
         "# Written by staff_make_sensitivity_table (tests/monitors/make_sensitivity_table.cpp) "
         "from\n"
         "# monitors::deriveSensitivityTable (src/monitors/SensitivityCurve.cpp); do not edit by "
         "hand.\n"
         "# sensor: ground sensitivity of sensor + preamplifier (paper Sect. 4, Fig. 8), straight "
         "in log-log\n"
         "#   through the anchors below (amplitude pT/sqrt(Hz)), end slopes continued.\n"
         "# nbr, hbr: sensor + 16-bit ADC quantisation (q = 10/65535 V, q^2/(6 fs) V^2/Hz) divided "
         "by\n"
         "#   |alpha(f)|^2 of the analytic instrument model (calibration::instrumentResponse, "
         "nominal) at\n"
         "#   25 Hz / 10 Hz filter and 450 Hz / 180 Hz filter: meaningful below each rate's "
         "Nyquist.\n"
         "# docs/science-monitors.md explains the derivation; "
         "services/quicklook/staffql/sensitivity.py\n"
         "#   draws the sensor column.\n";
  out << "# anchors_hz_pt:";
  for (std::size_t i = 0; i < kSensorAnchorsHzPt.size(); ++i)
    out << (i ? ", " : " ") << kSensorAnchorsHzPt[i][0] << ' ' << kSensorAnchorsHzPt[i][1];
  out << '\n' << kHeader << '\n';
  char line[160];
  for (const SensitivityRow& r : rows) {
    std::snprintf(line, sizeof line, "%.17g,%.17g,%.17g,%.17g\n", r.frequencyHz, r.psdNt2PerHz[0],
                  r.psdNt2PerHz[1], r.psdNt2PerHz[2]);
    out << line;
  }
  if (!out) throw core::ConfigError(path, "could not be written completely", "check the disk");
}

SensitivityCurve::SensitivityCurve(std::vector<SensitivityRow> rows, std::string source)
    : rows_(std::move(rows)), source_(std::move(source)) {
  if (rows_.size() < 2)
    throw core::ConfigError(source_, "holds fewer than 2 rows",
                            "regenerate it with staff_make_sensitivity_table");
  for (std::size_t i = 0; i < rows_.size(); ++i) {
    const SensitivityRow& r = rows_[i];
    if (!(r.frequencyHz > 0.0) || (i > 0 && !(r.frequencyHz > rows_[i - 1].frequencyHz)))
      throw core::ConfigError(
          source_, "row " + std::to_string(i + 1) + ": frequencies must be positive and ascending",
          "regenerate it with staff_make_sensitivity_table");
    for (double v : r.psdNt2PerHz)
      if (!(v > 0.0 && std::isfinite(v)))
        throw core::ConfigError(
            source_, "row " + std::to_string(i + 1) + ": a PSD is not positive and finite",
            "regenerate it with staff_make_sensitivity_table");
  }
}

SensitivityCurve SensitivityCurve::load(const std::string& path) {
  std::ifstream in(path);
  if (!in)
    throw core::ConfigError(
        path, "cannot be read",
        "give the sensitivity table's path (config/sensitivity/staff-sc-sensitivity.csv)");
  std::string line;
  int lineNo = 0;
  bool header = false;
  std::vector<SensitivityRow> rows;
  while (std::getline(in, line)) {
    ++lineNo;
    if (line.empty() || line[0] == '#') continue;
    if (!header) {
      if (line != kHeader)
        throw core::ConfigError(
            path, "line " + std::to_string(lineNo) + ": header is not '" + kHeader + "'",
            "regenerate it with staff_make_sensitivity_table");
      header = true;
      continue;
    }
    SensitivityRow r;
    std::istringstream s(line);
    char c1 = 0, c2 = 0, c3 = 0;
    if (!(s >> r.frequencyHz >> c1 >> r.psdNt2PerHz[0] >> c2 >> r.psdNt2PerHz[1] >> c3 >>
          r.psdNt2PerHz[2]) ||
        c1 != ',' || c2 != ',' || c3 != ',')
      throw core::ConfigError(
          path, "line " + std::to_string(lineNo) + ": not four numbers separated by commas",
          "regenerate it with staff_make_sensitivity_table");
    rows.push_back(r);
  }
  if (!header)
    throw core::ConfigError(path, "has no header line",
                            "regenerate it with staff_make_sensitivity_table");
  return SensitivityCurve(std::move(rows), path);
}

double SensitivityCurve::psdNt2PerHz(double frequencyHz, SensitivityColumn column) const {
  const int c = static_cast<int>(column);
  const double x = std::log10(std::max(frequencyHz, 1e-12));
  // The segment [i, i + 1] holding f, the end ones beyond the table.
  auto it = std::upper_bound(rows_.begin(), rows_.end(), frequencyHz,
                             [](double f, const SensitivityRow& r) { return f < r.frequencyHz; });
  std::size_t i = static_cast<std::size_t>(std::distance(rows_.begin(), it));
  i = std::clamp<std::size_t>(i, 1, rows_.size() - 1) - 1;
  const double x0 = std::log10(rows_[i].frequencyHz), x1 = std::log10(rows_[i + 1].frequencyHz);
  const double y0 = std::log10(rows_[i].psdNt2PerHz[c]),
               y1 = std::log10(rows_[i + 1].psdNt2PerHz[c]);
  if (x == x0) return rows_[i].psdNt2PerHz[c];
  return std::pow(10.0, y0 + (y1 - y0) * (x - x0) / (x1 - x0));
}

}  // namespace staff::monitors
