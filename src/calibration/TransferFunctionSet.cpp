// Transfer function set.
#include "calibration/TransferFunctionSet.hpp"

#include <algorithm>

#include "core/Error.hpp"

namespace staff::calibration {

std::uint64_t fnv1a(const void* data, std::size_t n, std::uint64_t h) {
  const auto* p = static_cast<const unsigned char*>(data);
  for (std::size_t i = 0; i < n; ++i) {
    h ^= p[i];
    h *= 0x100000001b3ULL;
  }
  return h;
}

std::string hex64(std::uint64_t v) {
  static constexpr char kHex[] = "0123456789abcdef";
  std::string s(16, '0');
  for (int i = 15; i >= 0; --i, v >>= 4) s[static_cast<std::size_t>(i)] = kHex[v & 0xF];
  return s;
}

void TransferFunctionConfig::validate() const {
  if (directory.empty())
    throw core::ConfigError("transfer_functions.directory", "is empty",
                            "name the directory holding sc{N}_{nbr|hbr}_{x|y|z}.csv");
  if (!(powerLineHalfWidthHz > 0.0))
    throw core::ConfigError("transfer_functions.power_line_half_width_hz", "must be > 0",
                            "use 2 (Hz)");
  for (double f : powerLineHz) {
    if (!(f > 0.0))
      throw core::ConfigError("transfer_functions.power_line_hz", "frequencies must be > 0",
                              "e.g. 50 and 150");
  }
}

std::string tableFileName(int spacecraft, core::BitRate rate, int axis) {
  static constexpr const char* kAxis[3] = {"x", "y", "z"};
  return "sc" + std::to_string(spacecraft) + "_" + std::string(core::bitRateName(rate)) + "_" +
         kAxis[axis] + ".csv";
}

TransferFunctionSet TransferFunctionSet::load(const TransferFunctionConfig& config,
                                              const std::vector<int>& spacecraft) {
  config.validate();
  TransferFunctionSet set;
  auto read = [&](int sc, core::BitRate rate, int axis) {
    TransferFunction tf =
        TransferFunction::load(config.directory + "/" + tableFileName(sc, rate, axis));
    if (!config.powerLineHz.empty())
      tf = smoothAround(tf, config.powerLineHz, config.powerLineHalfWidthHz);
    if (config.ftCorr && sc != 1) tf = applyFtCorr(tf, config.ftCorrMode);
    return tf;
  };
  std::vector<int> wanted = spacecraft;
  std::sort(wanted.begin(), wanted.end());
  for (int sc : wanted) {
    if (sc < 1 || sc > 4) throw core::ConfigError("spacecraft", "must be 1..4", "use 1, 2, 3 or 4");
    for (core::BitRate rate : {core::BitRate::kNbr, core::BitRate::kHbr}) {
      std::array<TransferFunction, 3> t;
      for (int axis = 0; axis < 3; ++axis) {
        if (sc == 1 && config.sc1FromMean) {
          std::vector<TransferFunction> others;
          for (int o = 2; o <= 4; ++o) others.push_back(read(o, rate, axis));
          t[axis] = complexMean(others, "SC1 = mean of SC2-4 " + tableFileName(1, rate, axis));
        } else {
          t[axis] = read(sc, rate, axis);
        }
      }
      set.tables_[{sc, static_cast<int>(rate)}] = std::move(t);
    }
  }
  std::uint64_t h = fnv1a(&config.ftCorr, sizeof config.ftCorr);
  h = fnv1a(&config.sc1FromMean, sizeof config.sc1FromMean, h);
  for (const auto& [key, tables] : set.tables_) {
    h = fnv1a(&key, sizeof key, h);
    for (const auto& tf : tables) {
      for (const auto& n : tf.nodes()) h = fnv1a(&n, sizeof n, h);
    }
  }
  set.fingerprint_ = h;
  return set;
}

const std::array<TransferFunction, 3>& TransferFunctionSet::get(int spacecraft,
                                                                core::BitRate rate) const {
  auto it = tables_.find({spacecraft, static_cast<int>(rate)});
  if (it == tables_.end())
    throw core::ConfigError("transfer_functions",
                            "no tables loaded for SC" + std::to_string(spacecraft) + " " +
                                std::string(core::bitRateName(rate)),
                            "add the spacecraft to the configuration");
  return it->second;
}

bool TransferFunctionSet::has(int spacecraft, core::BitRate rate) const {
  return tables_.count({spacecraft, static_cast<int>(rate)}) != 0;
}

}  // namespace staff::calibration
