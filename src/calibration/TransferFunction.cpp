// Transfer function tables: interpolation, CSV, corrections of paper Sect. 3.2.
#include "calibration/TransferFunction.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <numbers>
#include <set>
#include <sstream>
#include <string_view>
#include <system_error>

#include "core/Error.hpp"

namespace staff::calibration {
namespace {

using cd = std::complex<double>;

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r");
  if (b == std::string::npos) return "";
  const auto e = s.find_last_not_of(" \t\r");
  return s.substr(b, e - b + 1);
}

// A whole field as one finite decimal number (an optional leading '+', as an istream takes it):
// std::from_chars, correctly rounded as strtod is (istream's >> was 4 % of a staff calibration's
// instructions for the 24 tables).
bool parseDouble(std::string_view s, double& out) {
  if (s.size() > 1 && s[0] == '+' && s[1] != '-' && s[1] != '+') s.remove_prefix(1);
  const char* end = s.data() + s.size();
  const auto r = std::from_chars(s.data(), end, out);
  return r.ec == std::errc() && r.ptr == end && std::isfinite(out);
}

std::string_view trimView(std::string_view s) {
  const auto b = s.find_first_not_of(" \t\r");
  if (b == std::string_view::npos) return {};
  const auto e = s.find_last_not_of(" \t\r");
  return s.substr(b, e - b + 1);
}

cd fromGainPhase(double gain, double phaseDeg) {
  return std::polar(gain, phaseDeg * std::numbers::pi / 180.0);
}

std::vector<TransferFunctionNode> nodesFrom(const std::vector<double>& f,
                                            const std::vector<cd>& a) {
  std::vector<TransferFunctionNode> out;
  out.reserve(f.size());
  for (std::size_t i = 0; i < f.size(); ++i) {
    out.push_back({f[i], std::abs(a[i]), std::arg(a[i]) * 180.0 / std::numbers::pi});
  }
  return out;
}

}  // namespace

TransferFunction::TransferFunction(std::vector<TransferFunctionNode> nodes, std::string source)
    : nodes_(std::move(nodes)), source_(std::move(source)) {
  if (nodes_.size() < 2)
    throw core::ConfigError(
        source_, "a transfer function table needs at least two rows",
        "give frequency_hz,gain_v_per_nt,phase_deg rows covering f_cut to Nyquist");
  for (std::size_t i = 0; i < nodes_.size(); ++i) {
    const auto& n = nodes_[i];
    if (!(n.frequencyHz > 0.0) || !(n.gainVPerNt > 0.0) || !std::isfinite(n.phaseDeg))
      throw core::ConfigError(source_ + " row " + std::to_string(i + 1),
                              "frequency and gain must be positive and the phase finite",
                              "correct the row or remove it");
    if (i > 0 && !(n.frequencyHz > nodes_[i - 1].frequencyHz))
      throw core::ConfigError(source_ + " row " + std::to_string(i + 1),
                              "frequencies must be strictly ascending",
                              "sort the rows by frequency_hz");
  }
  // Unwrap: consecutive phases never differ by more than 180 degrees.
  for (std::size_t i = 1; i < nodes_.size(); ++i) {
    double d = nodes_[i].phaseDeg - nodes_[i - 1].phaseDeg;
    nodes_[i].phaseDeg -= 360.0 * std::round(d / 360.0);
  }
}

TransferFunction TransferFunction::load(const std::string& path) {
  std::ifstream in(path);
  if (!in)
    throw core::ConfigError(
        path, "cannot open the transfer function file",
        "check transfer_functions.directory (staffd configuration) or --tables, and the name "
        "sc{N}_{nbr|hbr}_{x|y|z}.csv");
  std::string line;
  int lineNo = 0;
  bool header = false;
  std::vector<TransferFunctionNode> nodes;
  while (std::getline(in, line)) {
    ++lineNo;
    const std::string t = trim(line);
    if (t.empty() || t[0] == '#') continue;
    if (!header) {
      if (t != "frequency_hz,gain_v_per_nt,phase_deg")
        throw core::ConfigError(path + ":" + std::to_string(lineNo),
                                "unexpected header '" + t + "'",
                                "the first line must be frequency_hz,gain_v_per_nt,phase_deg");
      header = true;
      continue;
    }
    // Three comma-separated fields (a trailing comma allowed, as getline's split took it).
    std::string_view rest(t), field[3];
    bool ok = true;
    for (int i = 0; i < 3 && ok; ++i) {
      const auto comma = rest.find(',');
      ok = i == 2 || comma != std::string_view::npos;
      field[i] = rest.substr(0, comma);
      rest = comma == std::string_view::npos ? std::string_view() : rest.substr(comma + 1);
    }
    TransferFunctionNode n;
    if (!ok || !rest.empty() || !parseDouble(trimView(field[0]), n.frequencyHz) ||
        !parseDouble(trimView(field[1]), n.gainVPerNt) ||
        !parseDouble(trimView(field[2]), n.phaseDeg))
      throw core::ConfigError(path + ":" + std::to_string(lineNo), "cannot read '" + t + "'",
                              "write three numbers: frequency_hz,gain_v_per_nt,phase_deg");
    nodes.push_back(n);
  }
  if (!header)
    throw core::ConfigError(path, "no header line",
                            "start the file with frequency_hz,gain_v_per_nt,phase_deg");
  return TransferFunction(std::move(nodes), path);
}

void TransferFunction::save(const std::string& path,
                            const std::vector<std::string>& comments) const {
  std::ofstream out(path);
  if (!out)
    throw core::ConfigError(path, "cannot write the transfer function file", "check the directory");
  for (const auto& c : comments) out << "# " << c << '\n';
  out << "frequency_hz,gain_v_per_nt,phase_deg\n";
  out.precision(17);
  for (const auto& n : nodes_)
    out << n.frequencyHz << ',' << n.gainVPerNt << ',' << n.phaseDeg << '\n';
}

std::complex<double> TransferFunction::evaluate(double frequencyHz, Interpolation mode) const {
  STAFF_ASSERT(!nodes_.empty(), "evaluate on an empty transfer function");
  const double f = std::abs(frequencyHz);
  cd value;
  if (f <= nodes_.front().frequencyHz) {
    value = fromGainPhase(nodes_.front().gainVPerNt, nodes_.front().phaseDeg);
  } else if (f >= nodes_.back().frequencyHz) {
    value = fromGainPhase(nodes_.back().gainVPerNt, nodes_.back().phaseDeg);
  } else {
    auto it =
        std::upper_bound(nodes_.begin(), nodes_.end(), f,
                         [](double x, const TransferFunctionNode& n) { return x < n.frequencyHz; });
    const auto& hi = *it;
    const auto& lo = *(it - 1);
    if (f == lo.frequencyHz) {
      value = fromGainPhase(lo.gainVPerNt, lo.phaseDeg);
    } else if (mode == Interpolation::kLogGainPhase) {
      const double t = (std::log10(f) - std::log10(lo.frequencyHz)) /
                       (std::log10(hi.frequencyHz) - std::log10(lo.frequencyHz));
      const double lnGain =
          std::log(lo.gainVPerNt) + t * (std::log(hi.gainVPerNt) - std::log(lo.gainVPerNt));
      const double phase = lo.phaseDeg + t * (hi.phaseDeg - lo.phaseDeg);
      value = fromGainPhase(std::exp(lnGain), phase);
    } else {
      const double t = (f - lo.frequencyHz) / (hi.frequencyHz - lo.frequencyHz);
      value = fromGainPhase(lo.gainVPerNt, lo.phaseDeg) * (1.0 - t) +
              fromGainPhase(hi.gainVPerNt, hi.phaseDeg) * t;
    }
  }
  return frequencyHz < 0 ? std::conj(value) : value;
}

void TransferFunction::requireCoverage(double fMinHz, double fMaxHz) const {
  // A relative slack of 1e-9 forgives tables written with rounded end frequencies.
  const double lo = nodes_.front().frequencyHz, hi = nodes_.back().frequencyHz;
  if (lo > fMinHz * (1 + 1e-9) || hi < fMaxHz * (1 - 1e-9)) {
    std::ostringstream what;
    what << "table covers " << lo << " to " << hi << " Hz but the calibration needs " << fMinHz
         << " to " << fMaxHz << " Hz (f_cut to Nyquist)";
    throw core::ConfigError(source_, what.str(),
                            "extend the table to the missing range, or raise f_cut / lower f_max");
  }
}

std::complex<double> ftCorr(double frequencyHz) {
  constexpr double kFch = 85.0, kFcb = 102.0;
  return 1.1 * cd(1.0, frequencyHz / kFch) / cd(1.0, frequencyHz / kFcb);
}

TransferFunction applyFtCorr(const TransferFunction& tf, FtCorrMode mode) {
  std::vector<double> f;
  std::vector<cd> a;
  for (const auto& n : tf.nodes()) {
    const cd c = ftCorr(n.frequencyHz);
    const cd v = fromGainPhase(n.gainVPerNt, n.phaseDeg);
    f.push_back(n.frequencyHz);
    a.push_back(mode == FtCorrMode::kMultiply ? v * c : v / c);
  }
  return TransferFunction(nodesFrom(f, a), tf.source() + " x FT_CORR");
}

TransferFunction complexMean(const std::vector<TransferFunction>& tfs, std::string source) {
  STAFF_ASSERT(!tfs.empty(), "complexMean of no tables");
  double lo = 0.0, hi = std::numeric_limits<double>::infinity();
  std::set<double> freqs;
  for (const auto& t : tfs) {
    lo = std::max(lo, t.nodes().front().frequencyHz);
    hi = std::min(hi, t.nodes().back().frequencyHz);
    for (const auto& n : t.nodes()) freqs.insert(n.frequencyHz);
  }
  std::vector<double> f;
  std::vector<cd> a;
  for (double x : freqs) {
    if (x < lo || x > hi) continue;
    cd sum = 0;
    for (const auto& t : tfs) sum += t.evaluate(x, Interpolation::kLogGainPhase);
    f.push_back(x);
    a.push_back(sum / static_cast<double>(tfs.size()));
  }
  auto nodes = nodesFrom(f, a);
  return TransferFunction(std::move(nodes), std::move(source));
}

TransferFunction smoothAround(const TransferFunction& tf, const std::vector<double>& frequenciesHz,
                              double halfWidthHz) {
  std::vector<TransferFunctionNode> nodes = tf.nodes();
  for (double fp : frequenciesHz) {
    std::size_t first = nodes.size(), last = 0;
    for (std::size_t i = 0; i < nodes.size(); ++i) {
      if (std::abs(nodes[i].frequencyHz - fp) <= halfWidthHz) {
        first = std::min(first, i);
        last = i;
      }
    }
    if (first == nodes.size() || first == 0 || last + 1 >= nodes.size())
      continue;  // nothing to bridge
    const auto lo = nodes[first - 1], hi = nodes[last + 1];
    for (std::size_t i = first; i <= last; ++i) {
      const double t = (std::log10(nodes[i].frequencyHz) - std::log10(lo.frequencyHz)) /
                       (std::log10(hi.frequencyHz) - std::log10(lo.frequencyHz));
      nodes[i].gainVPerNt = std::exp(std::log(lo.gainVPerNt) +
                                     t * (std::log(hi.gainVPerNt) - std::log(lo.gainVPerNt)));
      nodes[i].phaseDeg = lo.phaseDeg + t * (hi.phaseDeg - lo.phaseDeg);
    }
  }
  return TransferFunction(std::move(nodes), tf.source() + " smoothed");
}

}  // namespace staff::calibration
