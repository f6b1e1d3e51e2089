// staff decode FILE: raw packet file -> CSV of vector samples on stdout, JSON summary on stderr.
#include <cstdio>
#include <fstream>
#include <memory>
#include <variant>

#include "common/Args.hpp"
#include "common/CsvWriter.hpp"
#include "common/Json.hpp"
#include "staff/Commands.hpp"
#include "staff/TelemetryOptions.hpp"
#include "telemetry/RawFileReader.hpp"
#include "telemetry/TelemetryFrontEnd.hpp"

namespace staff::cli {
namespace {

constexpr const char* kHelp =
    R"(usage: staff decode FILE [--apid APID=SC:KIND ...] [--reorder-window N] [--time-step-confirm N]
                    [--max-skipped-fraction F] [--allow-cut-ends] [--fgm-csv PATH]

Decodes a raw packet file (ICD 1: concatenated CCSDS packets) and writes one CSV row per vector
sample on stdout:
  apid,seq_count,sc,rate,compression,segment,tt2000_ns,x_count,y_count,z_count,flags
rate and compression are the ICD codes (rate 0 = NBR, 1 = HBR; compression 0, 1, 2); segment
numbers start at 1 per APID; flags is the decimal quality bit set (docs/icd.md). A JSON summary
line goes to stderr (FGM vector packets, ICD 10, are counted there: accepted.fgm, fgm_vectors,
fgm_invalid_vectors). Exit status 0 when the file was read, even with rejected packets; 1 when it
is not a raw packet file (no valid packet, "no CCSDS packet found in the first 64 KiB; this looks
like CSV text ..."), ends inside a packet, or more than F of its octets are garbage.

  --apid APID=SC:KIND   map an APID (decimal or 0x hex) to spacecraft 1-4 and kind
                        science|sun_pulse|attitude|fgm; repeatable; replaces the default map
                        (APID = 0x100 * SC + kind code)
  --reorder-window N    science packets held for re-ordering (default 8)
  --time-step-confirm N a packet whose time does not follow on changes its stream's time base
                        only once N more packets follow on from it (ICD 8 v1.2; default 2;
                        0..64, 0 = at once)
  --max-skipped-fraction F  octets belonging to no packet above this fraction of the file make it
                        wrong input (default 0.1; 1 accepts any)
  --allow-cut-ends      FILE is a byte range of a longer recording: a packet cut at its start or
                        end is skipped, not an error
  --fgm-csv PATH        also write one CSV row per FGM vector (ICD 10) to PATH:
                          apid,seq_count,sc,period_us,tt2000_ns,bx_nt,by_nt,bz_nt,valid
                        B in GSE, nT, the binary32 values exactly; valid 0 for a vector FGM
                        flagged invalid (a NaN component)
)";

// One CSV row per FGM vector (--fgm-csv).
void writeFgmRows(CsvWriter& csv, const telemetry::FgmPacket& p) {
  for (int k = 0; k < p.n; ++k) {
    const auto& b = p.b[static_cast<std::size_t>(k)];
    csv.field(static_cast<unsigned>(p.header.apid))
        .field(static_cast<unsigned>(p.header.sequenceCount))
        .field(static_cast<unsigned>(p.spacecraft))
        .field(static_cast<std::uint64_t>(p.periodUs))
        .field(p.vectorTime(k))
        .field(static_cast<double>(b[0]))
        .field(static_cast<double>(b[1]))
        .field(static_cast<double>(b[2]))
        .field(telemetry::FgmPacket::valid(b) ? 1 : 0);
    csv.endRow();
  }
}

// One CSV row per science sample, in counts, with the segment the tracker gave it.
void writeScienceRows(CsvWriter& csv, const telemetry::TrackedScience& t) {
  const auto& p = t.packet;
  const core::SampleClock clock(p.t0, core::sampleRateHz(p.rate));
  for (int k = 0; k < p.n; ++k) {
    csv.field(static_cast<unsigned>(p.header.apid))
        .field(static_cast<unsigned>(p.header.sequenceCount))
        .field(static_cast<unsigned>(p.spacecraft))
        .field(static_cast<unsigned>(p.rate))
        .field(static_cast<unsigned>(p.compression))
        .field(static_cast<std::uint64_t>(t.segment))
        .field(clock.timeNs(k))
        .field(static_cast<unsigned>(p.counts[0][k]))
        .field(static_cast<unsigned>(p.counts[1][k]))
        .field(static_cast<unsigned>(p.counts[2][k]))
        .field(static_cast<std::uint64_t>(p.flags[k]));
    csv.endRow();
  }
}

// The JSON summary on stderr: what was read, accepted and rejected, per reason.
JsonObject decodeSummary(const std::string& path, const telemetry::FrontEndCounters& c,
                         const telemetry::RawReadStats& rs) {
  JsonObject rejected;
  for (std::size_t r = 0; r < telemetry::kRejectReasonCount; ++r)
    rejected.add(telemetry::rejectReasonName(static_cast<telemetry::RejectReason>(r)),
                 c.rejected[r]);
  JsonObject accepted;
  accepted.add("science", c.accepted[0])
      .add("sun_pulse", c.accepted[1])
      .add("attitude", c.accepted[2])
      .add("fgm", c.accepted[3]);
  JsonObject summary;
  summary.add("file", path)
      .add("bytes", rs.bytesRead)
      .add("packets", c.packets)
      .add("accepted", accepted)
      .add("rejected", rejected)
      .add("rejected_total", c.rejectedTotal())
      .add("duplicates", c.rejected[static_cast<std::size_t>(telemetry::RejectReason::kDuplicate)])
      .add("reordered", c.reordered)
      .add("segments", c.segments)
      .add("gaps", c.gaps)
      .add("missing_samples", c.missingSamples)
      .add("time_steps", c.timeSteps[0] + c.timeSteps[1] + c.timeSteps[2] + c.timeSteps[3])
      .add("samples", c.samples)
      .add("fgm_vectors", c.fgmVectors)
      .add("fgm_invalid_vectors", c.fgmInvalidVectors)
      .add("skipped_bytes", rs.skippedBytes)
      .add("resyncs", rs.resyncs)
      .add("truncated_tail_bytes", rs.truncatedTailBytes)
      .add("nonzero_padding", c.nonzeroPadding);
  return summary;
}

}  // namespace

int decodeCommand(int argc, char** argv) {
  Args args(argc, argv, 2, {"help", "allow-cut-ends"},
            {"apid", "reorder-window", "time-step-confirm", "max-skipped-fraction", "fgm-csv"});
  if (args.flag("help")) {
    std::fputs(kHelp, stdout);
    return 0;
  }
  if (args.positionals().size() != 1) throw UsageError("give exactly one FILE");
  const std::string path = args.positionals()[0];
  const telemetry::RawInputPolicy policy = rawInputPolicyFromArgs(args);
  if (!rawInputPathUsable("decode", path)) return 1;
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    std::fprintf(stderr, "staff decode: cannot open %s\n", path.c_str());
    return 1;
  }
  telemetry::TelemetryFrontEnd frontEnd(apidMapFromArgs(args), trackerConfigFromArgs(args));
  telemetry::RawFileReader reader(in, telemetry::RawInputPolicy::kSniffBytes);
  CsvWriter csv(stdout);
  csv.raw("apid,seq_count,sc,rate,compression,segment,tt2000_ns,x_count,y_count,z_count,flags\n");
  std::unique_ptr<std::FILE, int (*)(std::FILE*)> fgmFile(nullptr, &std::fclose);
  std::unique_ptr<CsvWriter> fgmCsv;
  if (const auto fgmPath = args.option("fgm-csv")) {
    fgmFile.reset(std::fopen(fgmPath->c_str(), "w"));
    if (!fgmFile) {
      std::fprintf(stderr, "staff decode: cannot write %s\n", fgmPath->c_str());
      return 1;
    }
    fgmCsv = std::make_unique<CsvWriter>(fgmFile.get());
    fgmCsv->raw("apid,seq_count,sc,period_us,tt2000_ns,bx_nt,by_nt,bz_nt,valid\n");
  }
  std::vector<telemetry::FrontEndItem> items;
  auto emit = [&](const std::vector<telemetry::FrontEndItem>& released) {
    for (const auto& item : released) {
      if (const auto* f = std::get_if<telemetry::FgmPacket>(&item); f && fgmCsv)
        writeFgmRows(*fgmCsv, *f);
      if (const auto* t = std::get_if<telemetry::TrackedScience>(&item)) writeScienceRows(csv, *t);
    }
  };
  std::span<const std::uint8_t> packet;
  std::uint64_t offset = 0;
  while (reader.next(packet, offset)) {
    items.clear();
    frontEnd.push(packet, items);
    emit(items);
  }
  items.clear();
  frontEnd.flush(items);
  emit(items);
  const bool outputOk =
      csv.flush() && (!fgmCsv || (fgmCsv->flush() && std::fflush(fgmFile.get()) == 0));

  const auto& c = frontEnd.counters();
  const JsonObject summary = decodeSummary(path, c, reader.stats());
  std::fprintf(stderr, "%s\n", summary.str().c_str());
  if (reader.inputError()) {
    std::fprintf(stderr, "staff decode: read error on %s\n", path.c_str());
    return 1;
  }
  if (!outputOk) {
    std::fprintf(stderr, "staff decode: could not write the CSV output\n");
    return 1;
  }
  const std::uint64_t valid = c.accepted[0] + c.accepted[1] + c.accepted[2] + c.accepted[3];
  return rawInputAcceptable("decode", path, reader, valid, policy) ? 0 : 1;
}

}  // namespace staff::cli
