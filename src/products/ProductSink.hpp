// Batch products of one spacecraft's pipeline output: samples in the requested frame, the DC field
// at its cadence, the optional spectrogram, to a netCDF-4 or CDF file or to CSV, in chunks so that
// memory stays bounded whatever the length of the input.
#pragma once

#include <cstdio>
#include <memory>
#include <vector>

#include "pipeline/DcCadence.hpp"
#include "pipeline/PipelineTypes.hpp"
#include "pipeline/SpectraAccumulator.hpp"
#include "products/ArchiveFile.hpp"
#include "products/CsvWriter.hpp"
#include "products/ProductSchema.hpp"

namespace staff::products {

// One chunk of samples, column by column (b: x, y, z per sample).
struct SampleColumns {
  std::vector<std::int64_t> unixNs, tt2000;
  std::vector<double> b;
  std::vector<std::uint32_t> quality, segment;
  // Per sample, only when ProductSink is asked for them (CSV --dc-out): SR2 x, y, |B|, phase,
  // theta.
  std::vector<double> dcX, dcY, bPerp, phaseDeg, thetaDeg;
  std::size_t size() const { return tt2000.size(); }
  void clear();
};
struct DcColumns {
  std::vector<std::int64_t> unixNs, tt2000;
  std::vector<double> bx, by, bPerp, phaseDeg, thetaDeg, spinPeriodS;
  std::vector<std::uint32_t> quality;
  std::size_t size() const { return tt2000.size(); }
  void clear();
};
struct SpectrumColumns {
  std::size_t bins = 0;  // frequency bins per spectrum (the file's frequency dimension)
  std::vector<std::int64_t> unixNs, tt2000, endTt2000;
  std::vector<std::uint32_t> segments, nfft;
  std::vector<double> frequency;  // bins per spectrum (NaN past the rate's nfft / 2 + 1)
  std::vector<double> psd;        // bins x 3 per spectrum
  std::size_t size() const { return tt2000.size(); }
  void clear();
};

// Where the columns go.
class ProductBackend {
 public:
  virtual ~ProductBackend() = default;
  virtual void samples(const SampleColumns& c) = 0;
  virtual void dc(const DcColumns& c) = 0;
  virtual void spectra(const SpectrumColumns& c) = 0;
  // After the last columns: the summary (archive files: global attributes) and the end of the file.
  virtual void finish(const RunSummary& summary) = 0;
};

// netCDF-4 or CDF: each column is appended to its variable.
class ArchiveBackend final : public ProductBackend {
 public:
  ArchiveBackend(std::unique_ptr<ArchiveFile> file, const ProductVariables& vars,
                 const std::vector<Attribute>& globals);
  void samples(const SampleColumns& c) override;
  void dc(const DcColumns& c) override;
  void spectra(const SpectrumColumns& c) override;
  void finish(const RunSummary& summary) override;

 private:
  std::unique_ptr<ArchiveFile> file_;
  ProductVariables vars_;
};

enum class CsvTime { kTt2000, kIso, kBoth };  // first column(s): tt2000_ns, time_utc, or both

// CSV rows: [time_utc,][tt2000_ns,]bx_nt,by_nt,bz_nt,quality; optionally `#` lines of metadata
// first, and the DC field of every sample in a second file.
class CsvBackend final : public ProductBackend {
 public:
  // `comments`: written as "# name: value" lines before the header (empty: none). `dcOut` may be
  // null.
  CsvBackend(std::FILE* out, std::FILE* dcOut, CsvTime time,
             const std::vector<Attribute>& comments);
  void samples(const SampleColumns& c) override;
  void dc(const DcColumns&) override {}
  void spectra(const SpectrumColumns&) override {}
  void finish(const RunSummary& summary) override;  // throws when a write failed

 private:
  void time(std::int64_t tt2000);
  CsvWriter out_;
  std::unique_ptr<CsvWriter> dc_;
  CsvTime time_;
  core::UtcConverter utc_;
  std::string iso_;  // scratch
};

// Receives the pipeline output in order. Stores the chunk being filled per record group, the DC
// cadence, the spectra accumulator and the summary so far. Not thread-safe.
class ProductSink {
 public:
  // `perSampleDc`: fill SampleColumns' DC columns (CSV --dc-out).
  ProductSink(const ProductOptions& options, ProductBackend& backend, bool perSampleDc = false);
  void add(const pipeline::PipelineOutput& po);
  // After the pipeline's flush: writes what is pending and ends the file.
  void finish();
  const RunSummary& summary() const { return summary_; }

 private:
  void sample(const pipeline::CalibratedSample& s);
  void spectrum(const pipeline::SpectrumResult& r);
  bool kept(core::Tt2000Ns t) const;
  void flushSamples();

  ProductOptions options_;
  ProductBackend* backend_;
  bool perSampleDc_;
  std::size_t bins_ = 0;   // frequency bins of the spectrogram
  SampleColumns samples_;  // the chunk being filled
  DcColumns dc_;
  SpectrumColumns spectra_;
  pipeline::DcCadence dcCadence_;
  std::unique_ptr<pipeline::SpectraAccumulator> spectraAcc_;  // when options_.spectra
  std::vector<pipeline::SpectrumResult> done_;                // scratch
  core::UtcConverter utc_;
  RunSummary summary_;
  std::optional<std::uint32_t> lastSegment_;
  core::Tt2000Ns lastTime_ = 0;  // of the last sample added (a segment end's spectra)
};

}  // namespace staff::products
