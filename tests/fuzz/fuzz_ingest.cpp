// libFuzzer target for the whole ingest path as staffd wires it (src/daemon/IngestStage.cpp): bytes
// -> packets (RawFileReader framing as in --replay, or one packet per length field as live ZeroMQ
// messages) -> TelemetryFrontEnd -> one SpacecraftPipeline per spacecraft -> calibrated samples.
// Checked: no crash or sanitizer report; per spacecraft, every sample the front end released comes
// out exactly once, in sampleIndex order; times increase within a segment; only defined quality
// bits; values are finite wherever the flags do not say a frame is unavailable.
//
// Input layout: octet 0 selects options (bit 0: --replay framing or live messages; bit 1: the
// replay or the live deconvolver latency; bit 2: prepareNextBlock after every packet, as a live
// staffd worker does in its idle time), the rest is the byte stream.
// The kernels are shorter than the CAA preset (64 NBR / 128 HBR instead of 1024 / 4096) so that one
// input runs in milliseconds; the code paths (direct and FFT windows, edges, segments) are the
// same.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <map>
#include <memory>
#include <span>
#include <sstream>
#include <string>
#include <vector>

#include "calibration/Calibration.hpp"
#include "calibration/CalibrationParams.hpp"
#include "calibration/TransferFunctionSet.hpp"
#include "core/Error.hpp"
#include "core/QualityFlags.hpp"
#include "pipeline/SpacecraftPipeline.hpp"
#include "telemetry/PacketDecoder.hpp"
#include "telemetry/RawFileReader.hpp"
#include "telemetry/TelemetryFrontEnd.hpp"

namespace {

using namespace staff;

constexpr core::QualityFlags kDefinedFlags = (core::kNoSpinModel << 1) - 1;

// The shipped tables and two short-kernel calibrations per spacecraft, made once per process.
const std::map<int, pipeline::RateCalibrations>& calibrations() {
  static const std::map<int, pipeline::RateCalibrations> cals = [] {
    calibration::TransferFunctionConfig tf;
    tf.directory = STAFF_SOURCE_DIR "/config/transfer-functions";
    const auto tables = calibration::TransferFunctionSet::load(tf, {1, 2, 3, 4});
    std::map<int, pipeline::RateCalibrations> m;
    for (int sc = 1; sc <= 4; ++sc) {
      auto nbr = calibration::CalibrationParams::caa(core::BitRate::kNbr);
      auto hbr = calibration::CalibrationParams::caa(core::BitRate::kHbr);
      nbr.nkern = 64;
      hbr.nkern = 128;
      m[sc].nbr = std::make_shared<const calibration::Calibration>(
          nbr, 25.0, tables.get(sc, core::BitRate::kNbr));
      m[sc].hbr = std::make_shared<const calibration::Calibration>(
          hbr, 450.0, tables.get(sc, core::BitRate::kHbr));
    }
    return m;
  }();
  return cals;
}

// Built once: ApidMap::defaults() validates and names every entry (strings).
const telemetry::ApidMap& defaultApids() {
  static const telemetry::ApidMap m = telemetry::ApidMap::defaults();
  return m;
}

struct Checked {
  std::unique_ptr<pipeline::SpacecraftPipeline> pipe;
  std::uint64_t released = 0;   // samples the front end released for this spacecraft
  std::uint64_t nextIndex = 0;  // the sampleIndex the next output must have
  std::uint32_t segment = 0;    // segment of the last output
  core::Tt2000Ns lastTime = 0;  // time of the last output
};

void check(Checked& c, const pipeline::PipelineOutput& out) {
  for (const pipeline::CalibratedSample& s : out.samples) {
    STAFF_ASSERT(s.sampleIndex == c.nextIndex, "every sample once, in sampleIndex order");
    STAFF_ASSERT((s.flags & ~kDefinedFlags) == 0, "only defined quality bits");
    STAFF_ASSERT(
        s.segment == c.segment ? s.time > c.lastTime || c.nextIndex == 0 : s.segment > c.segment,
        "time increases within a segment, segments in order");
    for (int k = 0; k < 3; ++k) {
      STAFF_ASSERT(std::isfinite(s.bScs.v[k]) && std::isfinite(s.bDss.v[k]),
                   "SCS and DSS always finite");
      if (!(s.flags & core::kNoSpinModel))
        STAFF_ASSERT(std::isfinite(s.bSr2.v[k]), "SR2 finite with a spin model");
      if (!(s.flags & (core::kNoSpinModel | core::kAttitudeMissing)))
        STAFF_ASSERT(std::isfinite(s.bGse.v[k]), "GSE finite with a spin model and an attitude");
    }
    c.nextIndex = s.sampleIndex + 1;
    c.segment = s.segment;
    c.lastTime = s.time;
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  const bool liveFraming = (data[0] & 1) != 0;
  const bool liveLatency = (data[0] & 2) != 0;
  const bool prepareIdle = (data[0] & 4) != 0;  // live: prepareNextBlock between packets, as staffd
  const std::span<const std::uint8_t> in(data + 1, size - 1);

  std::vector<std::vector<std::uint8_t>> packets;
  if (liveFraming) {
    std::size_t pos = 0;
    while (pos < in.size()) {
      std::size_t len = in.size() - pos;
      if (len >= telemetry::kPrimaryHeaderSize) {
        const std::size_t total = telemetry::parsePrimaryHeader(in.data() + pos).totalLength();
        if (total < len) len = total;
      }
      packets.emplace_back(in.begin() + static_cast<std::ptrdiff_t>(pos),
                           in.begin() + static_cast<std::ptrdiff_t>(pos + len));
      pos += len;
    }
  } else {
    std::istringstream file(std::string(reinterpret_cast<const char*>(in.data()), in.size()));
    telemetry::RawFileReader reader(file);
    std::span<const std::uint8_t> p;
    std::uint64_t offset = 0;
    while (reader.next(p, offset)) packets.emplace_back(p.begin(), p.end());
  }

  telemetry::TelemetryFrontEnd fe(defaultApids());
  std::map<int, Checked> scs;
  std::vector<telemetry::FrontEndItem> items;
  pipeline::PipelineOutput out;
  auto deliver = [&] {
    for (const auto& item : items) {
      const int sc = telemetry::itemSpacecraft(item);
      STAFF_ASSERT(sc >= 1 && sc <= 4, "the front end releases spacecraft 1..4 only");
      Checked& c = scs[sc];
      if (!c.pipe) {
        pipeline::PipelineConfig pc;
        pc.spacecraft = sc;
        pc.deconvolver.latency = liveLatency ? calibration::DeconvolverLatency::kLow
                                             : calibration::DeconvolverLatency::kThroughput;
        pc.deconvolver.effort = calibration::FftEffort::kEstimate;
        pc.deconvolver.directThreshold = 3;  // both the direct and the FFT windows get exercised
        c.pipe = std::make_unique<pipeline::SpacecraftPipeline>(pc, calibrations().at(sc));
      }
      if (const auto* t = std::get_if<telemetry::TrackedScience>(&item)) c.released += t->packet.n;
      out.clear();
      c.pipe->push(item, out);
      check(c, out);
    }
    items.clear();
  };
  for (const auto& p : packets) {
    fe.push(p, items);
    deliver();
    if (prepareIdle)
      for (auto& [sc, c] : scs) c.pipe->prepareNextBlock();
  }
  fe.flush(items);
  deliver();
  std::uint64_t released = 0;
  for (auto& [sc, c] : scs) {
    out.clear();
    c.pipe->flush(out);
    check(c, out);
    STAFF_ASSERT(c.pipe->samplesIn() == c.released && c.pipe->samplesOut() == c.released,
                 "every released sample is calibrated once");
    STAFF_ASSERT(c.nextIndex == c.released, "outputs are the released samples, each once");
    released += c.released;
  }
  STAFF_ASSERT(released == fe.counters().samples,
               "the pipelines take every sample the front end counts");
  return 0;
}
