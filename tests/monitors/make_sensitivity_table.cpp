// Writes config/sensitivity/staff-sc-sensitivity.csv from monitors::deriveSensitivityTable (the
// ground sensitivity and the analytic instrument model; docs/science-monitors.md, "Noise floor").
// Usage: staff_make_sensitivity_table OUT.csv. Test SensitivityCurve.ShippedTableIsTheDerivation
// fails when the shipped file and the derivation differ.
#include <cstdio>
#include <exception>

#include "monitors/SensitivityCurve.hpp"

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s OUT.csv\n", argv[0]);
    return 2;
  }
  try {
    const auto rows = staff::monitors::deriveSensitivityTable();
    staff::monitors::writeSensitivityTable(argv[1], rows);
    std::printf("%zu rows written to %s\n", rows.size(), argv[1]);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return 1;
  }
  return 0;
}
