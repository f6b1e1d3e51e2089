// Helpers of the tests that run `staff sim` and `staff calibrate` as processes: scratch
// directories, command lines, CSV files read by column name, least-squares sinusoids.
#pragma once

#include <sys/wait.h>

#include <Eigen/Dense>
#include <complex>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

namespace staff::testing {

namespace fs = std::filesystem;

inline fs::path workDir(const std::string& name) {
  const fs::path d = fs::path(STAFF_BINARY_DIR) / "tests" / "simulation" / ("tmp-" + name);
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

// Runs a command line; returns the exit status, stderr in `err`.
inline int run(const std::string& cmd, const fs::path& errFile, std::string* err = nullptr) {
  const int rc = std::system((cmd + " 2>" + errFile.string()).c_str());
  if (err) {
    std::ifstream in(errFile);
    std::stringstream ss;
    ss << in.rdbuf();
    *err = ss.str();
  }
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

// A CSV with a header: columns by name, numbers as double (tt2000 as int64).
struct Csv {
  std::map<std::string, std::size_t> column;
  std::vector<std::vector<double>> rows;
  std::vector<std::int64_t> time;  // first column, exact

  explicit Csv(const fs::path& path) {
    std::ifstream in(path);
    std::string line;
    std::getline(in, line);
    std::stringstream h(line);
    std::string name;
    for (std::size_t i = 0; std::getline(h, name, ','); ++i) column[name] = i;
    while (std::getline(in, line)) {
      // Cells parsed in place (strtod from each comma): the truth files have ~10^7 cells.
      std::vector<double> row;
      row.reserve(column.size());
      const char* p = line.c_str();
      time.push_back(std::strtoll(p, nullptr, 10));
      while (true) {
        if (std::strncmp(p, "nbr", 3) == 0 || std::strncmp(p, "hbr", 3) == 0) {
          row.push_back(p[0] == 'h' ? 1.0 : 0.0);
        } else {
          row.push_back(std::strtod(p, nullptr));
        }
        p = std::strchr(p, ',');
        if (p == nullptr) break;
        ++p;
      }
      rows.push_back(std::move(row));
    }
  }
  double at(std::size_t row, const std::string& name) const { return rows[row][column.at(name)]; }
};

// Least-squares A cos(2 pi f t + p) on the given rows: returns A e^{ip}.
inline std::complex<double> sinusoid(const std::vector<double>& t, const std::vector<double>& v,
                                     double f) {
  Eigen::Matrix2d a = Eigen::Matrix2d::Zero();
  Eigen::Vector2d b = Eigen::Vector2d::Zero();
  for (std::size_t i = 0; i < t.size(); ++i) {
    const double w = 2 * std::numbers::pi * f * t[i];
    const Eigen::Vector2d basis(std::cos(w), -std::sin(w));
    a += basis * basis.transpose();
    b += basis * v[i];
  }
  const Eigen::Vector2d x = a.ldlt().solve(b);
  return {x(0), x(1)};
}

}  // namespace staff::testing
