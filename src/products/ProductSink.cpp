// Batch products: pipeline output -> columns -> netCDF-4 / CDF / CSV.
#include "products/ProductSink.hpp"

#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>

#include "core/Error.hpp"
#include "frames/FrameChain.hpp"

namespace staff::products {
namespace {
constexpr double kDeg = 180.0 / std::numbers::pi;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
}  // namespace

void SampleColumns::clear() {
  for (auto* v : {&unixNs, &tt2000}) v->clear();
  for (auto* v : {&b, &dcX, &dcY, &bPerp, &phaseDeg, &thetaDeg}) v->clear();
  quality.clear();
  segment.clear();
}
void DcColumns::clear() {
  for (auto* v : {&unixNs, &tt2000}) v->clear();
  for (auto* v : {&bx, &by, &bPerp, &phaseDeg, &thetaDeg, &spinPeriodS}) v->clear();
  quality.clear();
}
void SpectrumColumns::clear() {
  for (auto* v : {&unixNs, &tt2000, &endTt2000}) v->clear();
  segments.clear();
  nfft.clear();
  frequency.clear();
  psd.clear();
}

// ---- archive files ------------------------------------------------------------------------------

ArchiveBackend::ArchiveBackend(std::unique_ptr<ArchiveFile> file, const ProductVariables& vars,
                               const std::vector<Attribute>& globals)
    : file_(std::move(file)), vars_(vars) {
  file_->define(vars_.specs, globals);
  const VariableSpec& label = vars_.specs[vars_.bLabel];
  std::string labels(3 * label.dims[1].size, '\0');
  const char* names[3] = {"Bx", "By", "Bz"};
  for (int c = 0; c < 3; ++c)
    labels.replace(static_cast<std::size_t>(c) * label.dims[1].size, 2, names[c]);
  file_->append(vars_.bLabel, labels.data(), 1);
}

void ArchiveBackend::samples(const SampleColumns& c) {
  const std::size_t n = c.size();
  file_->append(vars_.time, c.unixNs.data(), n);
  file_->append(vars_.timeTt2000, c.tt2000.data(), n);
  file_->append(vars_.b, c.b.data(), n);
  file_->append(vars_.quality, c.quality.data(), n);
  file_->append(vars_.segment, c.segment.data(), n);
}

void ArchiveBackend::dc(const DcColumns& c) {
  const std::size_t n = c.size();
  file_->append(vars_.dcTime, c.unixNs.data(), n);
  file_->append(vars_.dcTimeTt2000, c.tt2000.data(), n);
  file_->append(vars_.dcBx, c.bx.data(), n);
  file_->append(vars_.dcBy, c.by.data(), n);
  file_->append(vars_.bPerp, c.bPerp.data(), n);
  file_->append(vars_.phase, c.phaseDeg.data(), n);
  file_->append(vars_.theta, c.thetaDeg.data(), n);
  file_->append(vars_.spinPeriod, c.spinPeriodS.data(), n);
  file_->append(vars_.dcQuality, c.quality.data(), n);
}

void ArchiveBackend::spectra(const SpectrumColumns& c) {
  if (vars_.psd == ProductVariables::kNone) return;
  const std::size_t n = c.size();
  file_->append(vars_.spectrumTime, c.unixNs.data(), n);
  file_->append(vars_.spectrumTimeTt2000, c.tt2000.data(), n);
  file_->append(vars_.spectrumEndTt2000, c.endTt2000.data(), n);
  file_->append(vars_.spectrumSegments, c.segments.data(), n);
  file_->append(vars_.spectrumNfft, c.nfft.data(), n);
  file_->append(vars_.psdFrequency, c.frequency.data(), n);
  file_->append(vars_.psd, c.psd.data(), n);
}

void ArchiveBackend::finish(const RunSummary& summary) {
  file_->close(summaryAttributes(summary));
}

// ---- CSV ----------------------------------------------------------------------------------------

CsvBackend::CsvBackend(std::FILE* out, std::FILE* dcOut, CsvTime time,
                       const std::vector<Attribute>& comments)
    : out_(out), time_(time) {
  for (const Attribute& a : comments) {
    out_.raw("# ");
    out_.raw(a.name);
    out_.raw(": ");
    if (a.value.type == ValueType::kChar) {
      for (const char ch : a.value.text)
        out_.raw(ch == '\n' ? std::string_view(" ") : std::string_view(&ch, 1));
    } else {
      for (std::size_t i = 0; i < a.value.count(); ++i) {
        if (i) out_.raw(" ");
        switch (a.value.type) {
          case ValueType::kDouble:
            out_.raw(std::to_string(a.value.doubles[i]));
            break;
          case ValueType::kUInt32:
            out_.raw(std::to_string(a.value.uints[i]));
            break;
          default:
            out_.raw(std::to_string(a.value.ints[i]));
            break;
        }
      }
    }
    out_.raw("\n");
  }
  out_.raw(time == CsvTime::kTt2000 ? "tt2000_ns"
           : time == CsvTime::kIso  ? "time_utc"
                                    : "time_utc,tt2000_ns");
  out_.raw(",bx_nt,by_nt,bz_nt,quality\n");
  if (dcOut) {
    dc_ = std::make_unique<CsvWriter>(dcOut);
    dc_->raw("tt2000_ns,bx_sr2_nt,by_sr2_nt,b_perp_nt,phase_deg,theta_deg\n");
  }
}

void CsvBackend::time(std::int64_t tt2000) {
  if (time_ != CsvTime::kTt2000) {
    iso_.clear();
    utc_.appendIso(tt2000, iso_);
    out_.field(std::string_view(iso_));
  }
  if (time_ != CsvTime::kIso) out_.field(tt2000);
}

void CsvBackend::samples(const SampleColumns& c) {
  for (std::size_t i = 0; i < c.size(); ++i) {
    time(c.tt2000[i]);
    out_.field(c.b[3 * i])
        .field(c.b[3 * i + 1])
        .field(c.b[3 * i + 2])
        .field(static_cast<std::uint64_t>(c.quality[i]));
    out_.endRow();
    if (dc_) {
      dc_->field(c.tt2000[i])
          .field(c.dcX[i])
          .field(c.dcY[i])
          .field(c.bPerp[i])
          .field(c.phaseDeg[i])
          .field(c.thetaDeg[i]);
      dc_->endRow();
    }
  }
}

void CsvBackend::finish(const RunSummary&) {
  const bool ok = out_.flush() && (!dc_ || dc_->flush());
  if (!ok) throw std::runtime_error("writing the CSV output failed");
}

// ---- the sink -----------------------------------------------------------------------------------

ProductSink::ProductSink(const ProductOptions& options, ProductBackend& backend, bool perSampleDc)
    : options_(options),
      backend_(&backend),
      perSampleDc_(perSampleDc),
      dcCadence_(options.dcCadenceS) {
  STAFF_ASSERT(options.chunkRecords > 0, "chunk of at least one record");
  if (options_.spectra) {
    spectraAcc_ = std::make_unique<pipeline::SpectraAccumulator>(options_.spectraConfig);
    bins_ = static_cast<std::size_t>(
        std::max(options_.spectraConfig.nfftNbr, options_.spectraConfig.nfftHbr) / 2 + 1);
    spectra_.bins = bins_;
  }
}

bool ProductSink::kept(core::Tt2000Ns t) const {
  return (!options_.keepFrom || t >= *options_.keepFrom) &&
         (!options_.keepUntil || t < *options_.keepUntil);
}

void ProductSink::add(const pipeline::PipelineOutput& po) {
  // Samples and segment ends in order (as transport::MessageBuilder): a segment's spectra end with
  // its last sample.
  std::size_t si = 0;
  auto samplesUpTo = [&](std::uint64_t endIndex) {
    for (; si < po.samples.size() && po.samples[si].sampleIndex < endIndex; ++si)
      sample(po.samples[si]);
  };
  for (const pipeline::PipelineEvent& e : po.events) {
    if (e.kind != pipeline::EventKind::kSegmentEnd) continue;
    samplesUpTo(e.firstSampleIndex + e.samples);
    if (spectraAcc_) {
      spectraAcc_->endSegment(lastTime_, done_);
      for (const auto& r : done_) spectrum(r);
      done_.clear();
    }
  }
  samplesUpTo(std::numeric_limits<std::uint64_t>::max());
}

void ProductSink::sample(const pipeline::CalibratedSample& s) {
  lastTime_ = s.time;
  if (spectraAcc_) {
    spectraAcc_->add(s, done_);
    for (const auto& r : done_) spectrum(r);
    done_.clear();
  }
  const bool keep = kept(s.time);
  if (dcCadence_.take(s) && keep) {
    dc_.unixNs.push_back(utc_.unixNs(s.time));
    dc_.tt2000.push_back(s.time);
    dc_.bx.push_back(s.dcSr2.x());
    dc_.by.push_back(s.dcSr2.y());
    dc_.bPerp.push_back(s.bPerpNt());
    dc_.phaseDeg.push_back(s.dcPhaseRad() * kDeg);
    dc_.thetaDeg.push_back(s.thetaRad * kDeg);
    dc_.spinPeriodS.push_back(s.spinPeriodS);
    dc_.quality.push_back(s.flags);
    ++summary_.dcValues;
    if (dc_.size() >= kDcChunkRecords) {
      backend_->dc(dc_);
      dc_.clear();
    }
  }
  if (!keep) return;
  Eigen::Vector3d b = Eigen::Vector3d::Zero();
  const bool dc = options_.withDc;
  switch (options_.frame) {
    case OutFrame::kDss:
      b = s.bDss.v;
      break;
    case OutFrame::kSr2:
      b = dc ? Eigen::Vector3d(s.bSr2.v + s.dcSr2.v) : s.bSr2.v;
      break;
    case OutFrame::kIsr2:
      b = frames::FrameChain::sr2ToIsr2().matrix() *
          (dc ? Eigen::Vector3d(s.bSr2.v + s.dcSr2.v) : s.bSr2.v);
      break;
    case OutFrame::kGse:
      b = dc ? Eigen::Vector3d(s.bGse.v + s.dcGse.v) : s.bGse.v;
      break;
  }
  samples_.unixNs.push_back(utc_.unixNs(s.time));
  samples_.tt2000.push_back(s.time);
  samples_.b.insert(samples_.b.end(), {b.x(), b.y(), b.z()});
  samples_.quality.push_back(s.flags);
  samples_.segment.push_back(s.segment);
  if (perSampleDc_) {
    samples_.dcX.push_back(s.dcSr2.x());
    samples_.dcY.push_back(s.dcSr2.y());
    samples_.bPerp.push_back(s.bPerpNt());
    samples_.phaseDeg.push_back(s.dcPhaseRad() * kDeg);
    samples_.thetaDeg.push_back(s.thetaRad * kDeg);
  }
  if (!summary_.first) summary_.first = s.time;
  summary_.last = s.time;
  ++summary_.samples;
  (s.rate == core::BitRate::kNbr ? summary_.nbrSeen : summary_.hbrSeen) = true;
  if (!lastSegment_ || *lastSegment_ != s.segment) ++summary_.segments;
  lastSegment_ = s.segment;
  if (samples_.size() >= options_.chunkRecords) flushSamples();
}

void ProductSink::flushSamples() {
  if (samples_.size() == 0) return;
  backend_->samples(samples_);
  samples_.clear();
}

void ProductSink::spectrum(const pipeline::SpectrumResult& r) {
  if (!kept(r.start)) return;
  spectra_.unixNs.push_back(utc_.unixNs(r.start));
  spectra_.tt2000.push_back(r.start);
  spectra_.endTt2000.push_back(r.end);
  spectra_.segments.push_back(static_cast<std::uint32_t>(r.psd.segments));
  spectra_.nfft.push_back(static_cast<std::uint32_t>(r.nfft));
  for (std::size_t k = 0; k < bins_; ++k)
    spectra_.frequency.push_back(k < r.psd.frequencyHz.size() ? r.psd.frequencyHz[k] : kNaN);
  for (std::size_t k = 0; k < bins_; ++k)
    for (int c = 0; c < 3; ++c)
      spectra_.psd.push_back(k < r.psd.psd[c].size() ? r.psd.psd[c][k] : kNaN);
  ++summary_.spectra;
  if (spectra_.size() >= kSpectraChunkRecords) {
    backend_->spectra(spectra_);
    spectra_.clear();
  }
}

void ProductSink::finish() {
  flushSamples();
  if (dc_.size()) backend_->dc(dc_);
  dc_.clear();
  if (spectra_.size()) backend_->spectra(spectra_);
  spectra_.clear();
  backend_->finish(summary_);
}

}  // namespace staff::products
