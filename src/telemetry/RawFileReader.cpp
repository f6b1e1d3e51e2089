// Raw packet file reader and writer.
#include "telemetry/RawFileReader.hpp"

#include <stdio_ext.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <cstring>

#include "telemetry/Crc16.hpp"
#include "telemetry/PacketDecoder.hpp"
#include "telemetry/Packets.hpp"

namespace staff::telemetry {
namespace {
constexpr std::size_t kChunk = 64 * 1024;
constexpr int kConfirmDepth = 3;  // damaged packets in a row that can still be told from garbage
constexpr std::size_t kWindow = (kConfirmDepth + 1) * kMaxPacketSize + kChunk;
constexpr std::size_t kMaxBuffer = kWindow + kChunk;
constexpr std::size_t kInitialBuffer = 16 * 1024;  // doubled on demand up to kMaxBuffer
}  // namespace

// Neither array is value-initialised: only [begin_, end_) of buf_ and [begin_, end_] of crc_ are
// ever read.
RawFileReader::RawFileReader(std::istream& in, std::uint64_t giveUpWithoutPacketAfter)
    : in_(in),
      bufSize_(kInitialBuffer),
      buf_(new std::uint8_t[bufSize_]),
      crc_(new std::uint16_t[bufSize_ + 1]),
      giveUpAfter_(giveUpWithoutPacketAfter) {
  crc_[0] = 0;
}

void RawFileReader::grow(std::size_t n) {
  std::size_t size = bufSize_;
  while (size < n) size *= 2;
  size = std::min(size, kMaxBuffer);
  std::unique_ptr<std::uint8_t[]> buf(new std::uint8_t[size]);
  std::unique_ptr<std::uint16_t[]> crc(new std::uint16_t[size + 1]);
  std::memcpy(buf.get(), buf_.get() + begin_, available());
  std::memcpy(crc.get(), crc_.get() + begin_, (available() + 1) * sizeof(std::uint16_t));
  end_ -= begin_;
  begin_ = 0;
  buf_ = std::move(buf);
  crc_ = std::move(crc);
  bufSize_ = size;
}

std::size_t RawFileReader::ensure(std::size_t n) {
  if (available() >= n || eof_) return available();
  if (begin_ > 0) {  // compact (the running CRCs move with their octets and stay valid)
    std::memmove(buf_.get(), buf_.get() + begin_, available());
    std::memmove(crc_.get(), crc_.get() + begin_, (available() + 1) * sizeof(std::uint16_t));
    end_ -= begin_;
    begin_ = 0;
  }
  if (n > bufSize_) grow(n);
  while (available() < n && !eof_) {
    const std::size_t room = bufSize_ - end_;
    if (room == 0) break;  // cannot happen: requests never exceed the window (kMaxBuffer)
    in_.read(reinterpret_cast<char*>(buf_.get() + end_),
             static_cast<std::streamsize>(std::min(room, kChunk)));
    const auto got = static_cast<std::size_t>(in_.gcount());
    if (head_.size() < kHeadBytes) {
      const std::size_t keep = std::min(got, kHeadBytes - head_.size());
      head_.insert(head_.end(), buf_.get() + end_, buf_.get() + end_ + keep);
    }
    crc16Running(std::span<const std::uint8_t>(buf_.get() + end_, got), crc_[end_],
                 crc_.get() + end_ + 1);
    end_ += got;
    stats_.bytesRead += got;
    if (!in_) {
      eof_ = true;
      inputError_ = in_.bad();
    }
  }
  return available();
}

std::size_t RawFileReader::plausibleLength(std::size_t at) {
  if (ensure(at + kPrimaryHeaderSize) < at + kPrimaryHeaderSize) return 0;
  const PrimaryHeader h = parsePrimaryHeader(buf_.get() + begin_ + at);
  if (!primaryHeaderFixedFieldsValid(h)) return 0;
  const std::size_t len = h.totalLength();
  return len >= kMinPacketSize ? len : 0;
}

// The CRC of the candidate's octets before its CRC field, from the running CRCs in constant time
// (Crc16.hpp): the same value as crc16CcittFalse over them, which at every octet of a garbage run
// cost up to a whole claimed packet length (64 KiB), O(garbage x length) work.
bool RawFileReader::crcOk(std::size_t at, std::size_t len) {
  ++stats_.crcChecks;
  const std::size_t a = begin_ + at;
  const std::size_t b = a + len - kCrcSize;
  const std::uint16_t crc =
      crc16AfterZeros(static_cast<std::uint16_t>(kCrcInit ^ crc_[a]), b - a) ^ crc_[b];
  return crc == readBe16(buf_.get() + b);
}

bool RawFileReader::confirmed(std::size_t at, int depth) {
  const std::size_t len = plausibleLength(at);
  if (len == 0 || ensure(at + len) < at + len) return false;
  if (crcOk(at, len)) return true;
  if (depth == 0) return false;
  const std::size_t after = at + len;
  if (ensure(after + 1) == after) return true;  // the damaged packet ends the input
  return confirmed(after, depth - 1);
}

void RawFileReader::skip(std::size_t n) {
  if (!skipping_) {
    skipping_ = true;
    ++stats_.resyncs;
  }
  stats_.skippedBytes += n;
  begin_ += n;
  offset_ += n;
}

bool RawFileReader::next(std::span<const std::uint8_t>& packet, std::uint64_t& offset) {
  for (;;) {
    if (gaveUp_ ||
        (giveUpAfter_ > 0 && stats_.packets == 0 && stats_.skippedBytes >= giveUpAfter_)) {
      gaveUp_ = true;
      return false;
    }
    const std::size_t have = ensure(kPrimaryHeaderSize);
    if (have == 0) return false;
    if (have < kPrimaryHeaderSize) {  // a cut header at the end
      stats_.truncatedTailBytes += have;
      skip(have);
      return false;
    }
    const std::size_t len = plausibleLength(0);
    if (len == 0) {
      // Garbage: skip to the next offset whose fixed header fields can be valid (first octet
      // 0b00001xxx: version 0, type 0, secondary header; third 0b11xxxxxx: unsegmented), within
      // what is buffered; the same octets one at a time would skip, in one step.
      const std::uint8_t* p = buf_.get() + begin_;
      const std::size_t avail = available();
      std::size_t k = 1;
      while (k + kPrimaryHeaderSize <= avail &&
             ((p[k] & 0xF8) != 0x08 || (p[k + 2] & 0xC0) != 0xC0))
        ++k;
      skip(k);
      continue;
    }
    if (ensure(len) < len) {
      // Not enough input left for this packet: it is cut short, unless a real packet starts later.
      // The input has ended, so a good packet found by an earlier scan of this tail still lies
      // ahead while we have not reached it: scanning again would make the tail quadratic.
      const std::size_t rest = available();
      bool laterPacket = tailPacketAt_ > offset_;
      for (std::size_t at = 1; at + kMinPacketSize <= rest && !laterPacket; ++at) {
        const std::size_t l2 = plausibleLength(at);
        laterPacket = l2 != 0 && at + l2 <= rest && crcOk(at, l2);
        if (laterPacket) tailPacketAt_ = offset_ + at;
      }
      if (!laterPacket) {
        stats_.truncatedTailBytes += rest;
        skip(rest);
        return false;
      }
      skip(1);
      continue;
    }
    bool take = crcOk(0, len);
    if (!take) {
      const std::size_t after = len;
      take = ensure(after + 1) == after || confirmed(after, kConfirmDepth - 1);
    }
    if (!take) {
      skip(1);
      continue;
    }
    skipping_ = false;
    packet = std::span<const std::uint8_t>(buf_.get() + begin_, len);
    offset = offset_;
    begin_ += len;
    offset_ += len;
    ++stats_.packets;
    return true;
  }
}

struct RawFileWriter::File {
  std::FILE* f = nullptr;
};

RawFileWriter::RawFileWriter(const std::string& path, bool append)
    : file_(std::make_unique<File>()) {
  file_->f = std::fopen(path.c_str(), append ? "ab" : "wb");
}

RawFileWriter::~RawFileWriter() {
  if (file_->f) std::fclose(file_->f);
}

bool RawFileWriter::ok() const {
  return file_->f != nullptr && std::ferror(file_->f) == 0;
}

bool RawFileWriter::write(std::span<const std::uint8_t> packet) {
  if (!file_->f) return false;
  const std::size_t n = std::fwrite(packet.data(), 1, packet.size(), file_->f);
  bytes_ += n;
  return n == packet.size();
}

bool RawFileWriter::flush() {
  return file_->f && std::fflush(file_->f) == 0;
}

bool RawFileWriter::sync() {
  return flush() && ::fsync(::fileno(file_->f)) == 0;
}

bool RawFileWriter::truncate(std::uint64_t size) {
  if (!file_->f) return false;
  __fpurge(file_->f);  // unwritten buffered octets are dropped, not written at the next flush
  std::clearerr(file_->f);
  const bool ok = ::ftruncate(::fileno(file_->f), static_cast<off_t>(size)) == 0 &&
                  ::fseeko(file_->f, static_cast<off_t>(size), SEEK_SET) == 0;
  if (ok) bytes_ = size;
  return ok;
}

}  // namespace staff::telemetry
