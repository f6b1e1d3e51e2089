// Streaming reader of raw packet files (ICD 1: packets concatenated), constant memory, with
// resynchronisation over garbage and a truncated tail.
#pragma once

#include <cstdint>
#include <istream>
#include <memory>
#include <span>
#include <string>
#include <vector>

namespace staff::telemetry {

struct RawReadStats {
  std::uint64_t bytesRead = 0;           // octets taken from the input
  std::uint64_t packets = 0;             // candidate packets returned (including CRC failures)
  std::uint64_t skippedBytes = 0;        // octets that belonged to no packet (garbage, cut packets)
  std::uint64_t resyncs = 0;             // times the reader lost and regained packet alignment
  std::uint64_t truncatedTailBytes = 0;  // octets of an incomplete packet at the end of the input
  std::uint64_t crcChecks = 0;  // CRCs computed to frame packets (the resynchronisation work)
};

// Returns one candidate packet at a time. A candidate is a span whose primary header has the fixed
// ICD 2 values and a plausible length and either (a) whose CRC checks, or (b) whose CRC fails but
// which is followed by the end of input or by another candidate: then it is a damaged packet and
// the decoder rejects it for its CRC. Anything else is garbage: the reader advances one octet at a
// time until a header whose length and CRC check, counting the octets skipped. Framing costs
// constant time per CRC check (running CRCs over the buffer), so a damaged file costs linear work
// however long the lengths its garbage claims. Memory: a buffer and a running CRC (2 octets) per
// buffered octet, 16 KiB to start with, doubled when a request needs more, up to four maximal
// packets plus two read chunks (about 1.2 MB in all). Not thread-safe.
class RawFileReader {
 public:
  // Octets of the input kept for RawInputCheck's description of what a file holds instead of
  // packets.
  static constexpr std::size_t kHeadBytes = 4096;

  // `giveUpWithoutPacketAfter` > 0: next() ends the input (false, gaveUp()) once that many octets
  // were skipped before any packet, so that an endless input that holds no packet (/dev/zero, a
  // wrong file) ends instead of being scanned for ever (RawInputCheck's kSniffBytes). 0: no limit.
  explicit RawFileReader(std::istream& in, std::uint64_t giveUpWithoutPacketAfter = 0);

  // The next candidate, valid until the next call; false at the end of the input.
  bool next(std::span<const std::uint8_t>& packet, std::uint64_t& offset);
  const RawReadStats& stats() const { return stats_; }
  // True when the input stream failed (not at end of file).
  bool inputError() const { return inputError_; }
  // True when next() stopped at the giveUpWithoutPacketAfter limit (the input was not read to its
  // end).
  bool gaveUp() const { return gaveUp_; }
  // The first octets of the input (up to kHeadBytes), whatever they were.
  std::span<const std::uint8_t> head() const { return head_; }

 private:
  std::size_t available() const { return end_ - begin_; }
  // Makes at least `n` octets available if the input has them; returns what is available.
  std::size_t ensure(std::size_t n);
  // Length of a plausible packet starting at buffer offset `at` (0 when not plausible).
  std::size_t plausibleLength(std::size_t at);
  bool crcOk(std::size_t at, std::size_t len);
  // A packet starting at `at` is confirmed by a CRC, by the end of input after it, or (up to
  // `depth` more) by a confirmed packet after it.
  bool confirmed(std::size_t at, int depth);
  void skip(std::size_t n);
  // Reallocates the buffers (compacted) to hold at least `n` octets.
  void grow(std::size_t n);

  std::istream& in_;
  std::size_t bufSize_;
  std::unique_ptr<std::uint8_t[]> buf_;  // [begin_, end_) holds unread input
  std::unique_ptr<std::uint16_t[]>
      crc_;  // crc_[i]: running CRC of buf_[0, i) from any start (valid
             // for i in [begin_, end_]; Crc16.hpp crc16AfterZeros)
  std::size_t begin_ = 0;
  std::size_t end_ = 0;
  std::uint64_t offset_ = 0;  // input offset of buf_[begin_]
  bool eof_ = false;
  bool inputError_ = false;
  bool skipping_ = false;          // inside a run of skipped octets
  std::uint64_t giveUpAfter_ = 0;  // skipped octets before any packet that end the input (0: never)
  bool gaveUp_ = false;            // next() ended the input at that limit
  std::vector<std::uint8_t> head_;  // the first kHeadBytes octets read
  std::uint64_t tailPacketAt_ = 0;  // after the end of input: offset of the first good packet that
                                    // a scan for one found in the tail (0: none found)
  RawReadStats stats_;
};

// Appends packets to a raw packet file.
class RawFileWriter {
 public:
  explicit RawFileWriter(const std::string& path, bool append = false);
  ~RawFileWriter();
  RawFileWriter(const RawFileWriter&) = delete;
  RawFileWriter& operator=(const RawFileWriter&) = delete;

  bool ok() const;
  bool write(std::span<const std::uint8_t> packet);
  bool flush();
  // flush() and fsync(2): the octets written so far survive a power loss (a journal's policy).
  bool sync();
  // Discards everything from octet `size` on, buffered or already in the file, and writes on from
  // there: a journal takes back a packet whose write failed (disk full), so that the file holds
  // whole packets only and a buffered remnant is never written later.
  bool truncate(std::uint64_t size);
  std::uint64_t bytesWritten() const { return bytes_; }

 private:
  struct File;
  std::unique_ptr<File> file_;  // the open output file
  std::uint64_t bytes_ = 0;     // octets written so far
};

}  // namespace staff::telemetry
