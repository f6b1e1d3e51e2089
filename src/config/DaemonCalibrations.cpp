// Table loading and kernel design for staffd, shared by --check-config and the daemon.
#include "config/DaemonCalibrations.hpp"

#include <cstdio>
#include <filesystem>

#include "calibration/TransferFunctionSet.hpp"
#include "core/BitRate.hpp"
#include "core/Error.hpp"

namespace staff::transport {
namespace {

[[noreturn]] void tableError(const DaemonConfig& cfg, const std::string& table,
                             const std::string& problem, const std::string& fix) {
  throw ConfigFileError(cfg.path, 0, 0,
                        "transfer_functions.directory: table " + table + ": " + problem, fix);
}

}  // namespace

DaemonCalibrations loadDaemonCalibrations(const DaemonConfig& cfg) {
  const auto ids = cfg.spacecraftIds();
  // A directory (or anything but a file) where a table should be: named as such, not read as an
  // empty table.
  for (const int sc : ids) {
    for (const core::BitRate rate : {core::BitRate::kNbr, core::BitRate::kHbr}) {
      for (int axis = 0; axis < 3; ++axis) {
        const std::string path =
            cfg.transferFunctions.directory + "/" + calibration::tableFileName(sc, rate, axis);
        std::error_code ec;
        const auto st = std::filesystem::status(path, ec);
        if (std::filesystem::exists(st) && !std::filesystem::is_regular_file(st))
          tableError(cfg, path, "is not a regular file (a directory?)",
                     "put the table file sc{N}_{nbr|hbr}_{x|y|z}.csv there");
      }
    }
  }
  DaemonCalibrations out;
  try {
    const auto tables = calibration::TransferFunctionSet::load(cfg.transferFunctions, ids);
    std::uint64_t combined = tables.fingerprint();
    for (const auto& pc : cfg.spacecraft) {
      const int sc = pc.spacecraft;
      pipeline::RateCalibrations r;
      constexpr auto kNbrHz = static_cast<double>(core::sampleRateHz(core::BitRate::kNbr));
      constexpr auto kHbrHz = static_cast<double>(core::sampleRateHz(core::BitRate::kHbr));
      r.nbr = std::make_shared<const calibration::Calibration>(cfg.nbr, kNbrHz,
                                                               tables.get(sc, core::BitRate::kNbr));
      r.hbr = std::make_shared<const calibration::Calibration>(cfg.hbr, kHbrHz,
                                                               tables.get(sc, core::BitRate::kHbr));
      out.bySpacecraft[sc] = r;
      out.ids[sc] = {rateCalibrationId(cfg.nbr, tables, sc, core::BitRate::kNbr),
                     rateCalibrationId(cfg.hbr, tables, sc, core::BitRate::kHbr)};
      const std::string both = cfg.nbr.describe() + cfg.hbr.describe();
      combined = calibration::fnv1a(both.data(), both.size(), combined);
    }
    out.combinedId = calibration::hex64(combined);
  } catch (const core::ConfigError& e) {
    // The library names the table file (and line) as the field.
    tableError(cfg, e.field(), e.problem(), e.fix());
  }
  return out;
}

std::string rateCalibrationId(const calibration::CalibrationParams& params,
                              const calibration::TransferFunctionSet& tables, int spacecraft,
                              core::BitRate rate) {
  const std::string text = params.describe() + ";sc=" + std::to_string(spacecraft) +
                           ";rate=" + std::string(core::bitRateName(rate));
  std::uint64_t h = calibration::fnv1a(text.data(), text.size());
  for (const auto& tf : tables.get(spacecraft, rate)) {
    const auto& nodes = tf.nodes();
    const std::uint64_t n = nodes.size();  // the axes' tables are told apart by their lengths
    h = calibration::fnv1a(&n, sizeof n, h);
    for (const auto& node : nodes) {
      for (const double v : {node.frequencyHz, node.gainVPerNt, node.phaseDeg})
        h = calibration::fnv1a(&v, sizeof v, h);
    }
  }
  return calibration::hex64(h);
}

std::string pipelineId(const DaemonConfig& cfg) {
  v1::StaffdConfig shaping;
  *shaping.mutable_apid_map() = cfg.effective.apid_map();
  *shaping.mutable_tracker() = cfg.effective.tracker();
  *shaping.mutable_spacecraft() = cfg.effective.spacecraft();
  shaping.mutable_calibration()->set_gse_high_pass_hz(
      cfg.effective.calibration().gse_high_pass_hz());
  const auto& o = cfg.effective.output();
  auto* so = shaping.mutable_output();
  so->set_block_seconds(o.block_seconds());
  so->set_dc_cadence_s(o.dc_cadence_s());
  so->set_spectra_interval_s(o.spectra_interval_s());
  so->set_spectra_nfft(o.spectra_nfft());
  so->set_publish_gse(o.publish_gse());
  // The science monitors' settings shape the xcal / waves / noise messages.
  *shaping.mutable_monitors() = cfg.effective.monitors();
  std::string bytes;
  shaping.SerializeToString(&bytes);  // no map fields: the encoding is deterministic
  return calibration::hex64(calibration::fnv1a(bytes.data(), bytes.size()));
}

}  // namespace staff::transport
