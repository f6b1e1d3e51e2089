// What a product file holds (netCDF-4 and CDF alike): the variables with their CF-1.10 and ISTP
// attributes, and the global attributes that make the file self-describing (docs/products.md).
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "calibration/CalibrationParams.hpp"
#include "core/Time.hpp"
#include "pipeline/SpectraAccumulator.hpp"
#include "products/ArchiveFile.hpp"

namespace staff::products {

// The frame of the `b` variable (and of the CSV columns).
enum class OutFrame { kDss, kSr2, kIsr2, kGse };
std::optional<OutFrame> parseOutFrame(std::string_view s);  // "dss", "sr2", "isr2", "gse"
std::string_view outFrameName(OutFrame f);                  // "DSS", "SR2", "ISR2", "GSE"

struct ProductOptions {
  OutFrame frame = OutFrame::kDss;
  bool withDc = false;   // the spin-plane DC field added back (sr2, isr2, gse)
  bool spectra = false;  // the batch spectrogram (psd and its axes)
  pipeline::SpectraConfig spectraConfig{4.0, 256, 1024, pipeline::SpectraTiling::kAlignedUtc};
  double dcCadenceS = 1.0;  // dc_* variables: the dc.sr2 topic's cadence
  // Only samples (DC values, spectra by their first sample) with keepFrom <= time < keepUntil.
  std::optional<core::Tt2000Ns> keepFrom, keepUntil;
  std::size_t chunkRecords = 16384;  // samples per chunk and per write (b: 384 KiB)
  int compressionLevel = 0;          // 0 none, 1..9 deflate (netCDF) / GZIP (CDF)
};

// Where the calibration of one rate came from.
struct RateCalibrationInfo {
  std::string rate;  // "nbr" or "hbr"
  calibration::CalibrationParams params;
  std::string calibrationId;
  std::vector<std::pair<std::string, std::string>> tables;  // file name, SHA-256 (x, y, z)
};

// Everything known before the data about the run that makes the file.
struct ProductInfo {
  int spacecraft = 1;
  std::string preset;
  std::vector<RateCalibrationInfo> rates;  // the rates the configuration calibrates
  std::string inputFile;                   // as given
  std::string inputSha256;
  std::string softwareVersion;
  std::string softwareCommit;
  std::string creationTime;   // ISO 8601 UTC
  std::string logicalFileId;  // the output's name without directory and extension
  std::string commandLine;    // for `history`
};

// What the data turned out to be (global attributes written at the end).
struct RunSummary {
  std::uint64_t samples = 0, dcValues = 0, spectra = 0;
  std::optional<core::Tt2000Ns> first, last;
  bool nbrSeen = false, hbrSeen = false;
  std::uint32_t segments = 0;  // distinct segment numbers written
};

// Records per chunk and per write of the DC field (1024 values: 8 KiB per variable) and of the
// spectra (a spectrum is up to 513 x 3 doubles: 16 of them are 197 KB). netCDF stores every
// chunk whole, so a chunk far longer than the data would only pad a short file.
inline constexpr std::size_t kDcChunkRecords = 1024;
inline constexpr std::size_t kSpectraChunkRecords = 16;

// Indices of the variables in ProductVariables::specs (kNone: not in this file).
struct ProductVariables {
  static constexpr std::size_t kNone = static_cast<std::size_t>(-1);
  std::vector<VariableSpec> specs;
  std::size_t time = kNone, timeTt2000 = kNone, b = kNone, quality = kNone, segment = kNone,
              bLabel = kNone;
  std::size_t dcTime = kNone, dcTimeTt2000 = kNone, dcBx = kNone, dcBy = kNone, bPerp = kNone,
              phase = kNone, theta = kNone, spinPeriod = kNone, dcQuality = kNone;
  std::size_t spectrumTime = kNone, spectrumTimeTt2000 = kNone, spectrumEndTt2000 = kNone,
              spectrumSegments = kNone, spectrumNfft = kNone, psdFrequency = kNone, psd = kNone;
  std::size_t frequencyBins = 0;  // the frequency dimension: the largest nfft / 2 + 1
};

ProductVariables productVariables(const ProductOptions& options);
std::vector<Attribute> globalAttributes(const ProductInfo& info, const ProductOptions& options);
std::vector<Attribute> summaryAttributes(const RunSummary& summary);
// "key=value;key=value" of CalibrationParams::describe() as pairs, so that every parameter (also
// those added later) reaches the file without a list kept here.
std::vector<std::pair<std::string, std::string>> describeFields(
    const calibration::CalibrationParams& params);

}  // namespace staff::products
