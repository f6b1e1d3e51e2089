// Whether a raw packet input (ICD 1) held packets, judged from RawFileReader's accounting, and what
// it looks like when it did not: the one check behind staff decode, staff calibrate, staff replay
// and staffd --replay (issue 14 item 5, issue 19 items 4 and 11).
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <string>

#include "telemetry/RawFileReader.hpp"

namespace staff::telemetry {

struct RawInputPolicy {
  // An input whose skipped octets (garbage, cut packets) exceed this fraction of it is wrong input.
  double maxSkippedFraction = 0.1;
  // The input is a byte range cut out of a longer recording (reprocess-day.sh: a neighbour's tail
  // and head): a packet cut at either end is expected, not an error (still counted as skipped).
  bool cutEndsAllowed = false;
  // No packet within this many skipped octets: not a raw packet file. Readers give up there
  // (RawFileReader's giveUpWithoutPacketAfter), so that /dev/zero or an endless wrong stream ends.
  static constexpr std::uint64_t kSniffBytes = 64 * 1024;

  // Throws core::ConfigError naming `option` unless maxSkippedFraction is in [0, 1].
  void validate(const std::string& option = "--max-skipped-fraction") const;
};

enum class RawInputEnd : std::uint8_t {
  kComplete,     // read to its end, or to the reader's give-up
  kInterrupted,  // stopped before its end (SIGINT/SIGTERM): only what was read is judged
};

// What one read of an input found. `validPackets`: packets that passed the caller's checks (the
// telemetry front end's accepted packets, or, without a decoder, those whose header and CRC check).
struct RawInputReport {
  RawReadStats stats;
  std::span<const std::uint8_t> head;  // the input's first octets (RawFileReader::head)
  std::uint64_t validPackets = 0;
  bool gaveUp = false;  // the reader stopped at kSniffBytes without a packet
  RawInputEnd end = RawInputEnd::kComplete;
};

// nullopt when the input is acceptable; otherwise one line saying what is wrong and, when it held
// no packet, what it looks like instead, e.g. "no CCSDS packet found in the first 64 KiB; this
// looks like CSV text (first line 'tt2000_ns,bx_nt,by_nt,bz_nt,quality')".
std::optional<std::string> rawInputProblem(const RawInputReport& report,
                                           const RawInputPolicy& policy);

// What octets look like, in words: "CSV text (first line '...')", "zero octets only", "gzip-
// compressed data", "random-looking binary data (7.95 bits of entropy per octet)", ...
std::string describeContent(std::span<const std::uint8_t> head);

// A path that cannot be read as a raw packet input whatever it holds (missing, a directory):
// the problem in words; nullopt otherwise (regular files, FIFOs, character devices).
std::optional<std::string> rawInputPathProblem(const std::string& path);

}  // namespace staff::telemetry
