// The wrong-input check of raw packet inputs and the description of what a wrong input holds.
#include "telemetry/RawInputCheck.hpp"

#include <sys/stat.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string_view>

#include "core/Error.hpp"
#include "telemetry/Packets.hpp"

namespace staff::telemetry {
namespace {

std::string percent(double fraction) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.1f%%", 100.0 * fraction);
  return buf;
}

bool startsWith(std::span<const std::uint8_t> head, std::string_view magic) {
  return head.size() >= magic.size() && std::memcmp(head.data(), magic.data(), magic.size()) == 0;
}

// Octets that text (ASCII or UTF-8) is made of: printable, tab, newline, carriage return, and
// well-formed UTF-8 sequences. A sequence cut by the end of `head` still counts as text.
bool looksLikeText(std::span<const std::uint8_t> head) {
  for (std::size_t i = 0; i < head.size();) {
    const std::uint8_t c = head[i];
    if (c == '\t' || c == '\n' || c == '\r' || (c >= 0x20 && c < 0x7F)) {
      ++i;
      continue;
    }
    const std::size_t len = (c & 0xE0) == 0xC0   ? 2
                            : (c & 0xF0) == 0xE0 ? 3
                            : (c & 0xF8) == 0xF0 ? 4
                                                 : 0;
    if (len == 0) return false;
    for (std::size_t k = 1; k < len; ++k)
      if (i + k < head.size() && (head[i + k] & 0xC0) != 0x80) return false;
    i += len;
  }
  return true;
}

// The first line of text, at most 60 characters, control characters as '?'.
std::string firstLine(std::span<const std::uint8_t> head) {
  std::string line;
  for (const std::uint8_t c : head) {
    if (c == '\n' || c == '\r') break;
    if (line.size() == 60) {
      line += "...";
      break;
    }
    line += c < 0x20 ? '?' : static_cast<char>(c);
  }
  return line;
}

// CSV: at least two complete lines, the same number (>= 1) of commas on each of the first ones.
bool looksLikeCsv(std::span<const std::uint8_t> head) {
  int lines = 0;
  std::size_t commas = 0, first = 0;
  for (std::size_t i = 0; i < head.size() && lines < 5; ++i) {
    if (head[i] == ',') ++commas;
    if (head[i] != '\n') continue;
    if (lines == 0) first = commas;
    if (commas != first || commas == 0) return false;
    ++lines;
    commas = 0;
  }
  return lines >= 2;
}

double entropyBitsPerOctet(std::span<const std::uint8_t> head) {
  std::array<std::size_t, 256> count{};
  for (const std::uint8_t c : head) ++count[c];
  double h = 0.0;
  for (const std::size_t n : count) {
    if (n == 0) continue;
    const double p = static_cast<double>(n) / static_cast<double>(head.size());
    h -= p * std::log2(p);
  }
  return h;
}

std::string octets(std::uint64_t n) {
  return std::to_string(n) + (n == 1 ? " octet" : " octets");
}

}  // namespace

void RawInputPolicy::validate(const std::string& option) const {
  if (!(maxSkippedFraction >= 0.0 && maxSkippedFraction <= 1.0))
    throw core::ConfigError(
        option, "must be a fraction in [0, 1]",
        "give e.g. 0.1 (the default: at most 10% of the input may be garbage), 1 to accept any");
}

std::string describeContent(std::span<const std::uint8_t> head) {
  if (head.empty()) return "nothing (0 octets)";
  bool same = true;
  for (const std::uint8_t c : head) same = same && c == head[0];
  char hex[64];
  if (same) {
    if (head[0] == 0) return "zero octets only (0x00)";
    std::snprintf(hex, sizeof hex, "one octet repeated (0x%02X)", static_cast<unsigned>(head[0]));
    return hex;
  }
  using namespace std::string_view_literals;
  struct Magic {
    std::string_view bytes;
    const char* what;
  };
  static constexpr Magic kMagic[] = {
      {"\x1F\x8B"sv, "gzip-compressed data"},
      {"\x28\xB5\x2F\xFD"sv, "zstd-compressed data"},
      {"\xFD"
       "7zXZ\0"sv,
       "xz-compressed data"},
      {"BZh"sv, "bzip2-compressed data"},
      {"PK\x03\x04"sv, "a zip archive"},
      {"\x7F"
       "ELF"sv,
       "an ELF executable or library"},
      {"\x89"
       "HDF"sv,
       "an HDF5 or netCDF-4 file"},
      {"CDF\x01"sv, "a netCDF classic file"},
      {"CDF\x02"sv, "a netCDF 64-bit offset file"},
      {"\xCD\xF3\x00\x01"sv, "a CDF file"},
      {"\x89"
       "PNG"sv,
       "a PNG image"},
      {"%PDF"sv, "a PDF document"},
  };
  for (const auto& m : kMagic)
    if (startsWith(head, m.bytes)) return m.what;
  if (looksLikeText(head)) {
    const std::string line = firstLine(head);
    const char c = static_cast<char>(head[0]);
    const char* kind = looksLikeCsv(head)       ? "CSV text"
                       : (c == '{' || c == '[') ? "JSON text"
                                                : "text";
    return std::string(kind) + " (first line '" + line + "')";
  }
  const double h = entropyBitsPerOctet(head);
  char buf[160];
  if (head.size() >= 256 && h > 7.5) {
    std::snprintf(buf, sizeof buf, "random-looking binary data (%.2f bits of entropy per octet)",
                  h);
  } else {
    std::snprintf(buf, sizeof buf, "binary data that is not CCSDS packets (first octets");
    for (std::size_t i = 0; i < std::min<std::size_t>(8, head.size()); ++i) {
      std::snprintf(hex, sizeof hex, " %02X", static_cast<unsigned>(head[i]));
      std::strncat(buf, hex, sizeof buf - std::strlen(buf) - 1);
    }
    std::strncat(buf, ")", sizeof buf - std::strlen(buf) - 1);
  }
  return buf;
}

std::optional<std::string> rawInputProblem(const RawInputReport& r, const RawInputPolicy& policy) {
  const RawReadStats& s = r.stats;
  const bool interrupted = r.end == RawInputEnd::kInterrupted;
  if (s.bytesRead == 0)
    return interrupted ? "stopped before any octet was read: no packet"
                       : "the input is empty (0 octets): no packet";
  if (s.packets == 0) {
    const std::string looks = "; this looks like " + describeContent(r.head);
    if (r.gaveUp)
      return "no CCSDS packet found in the first " +
             std::to_string(RawInputPolicy::kSniffBytes / 1024) + " KiB" + looks;
    if (interrupted)
      return "no CCSDS packet in the " + octets(s.bytesRead) + " read before the stop" + looks;
    return "no CCSDS packet in its " + octets(s.bytesRead) + looks;
  }
  if (r.validPackets == 0)
    return "none of its " + std::to_string(s.packets) +
           " packets is valid (each one was rejected: CRC, header or content)";
  // Fewer tail octets than a primary header are garbage like any other (counted as skipped); from a
  // whole header on, the reader found a packet start whose length runs past the end: a cut packet.
  if (!interrupted && !policy.cutEndsAllowed && s.truncatedTailBytes >= kPrimaryHeaderSize)
    return "it ends inside a packet: the last " + octets(s.truncatedTailBytes) + " (from offset " +
           std::to_string(s.bytesRead - s.truncatedTailBytes) +
           ") are an incomplete packet, cut short after " + std::to_string(s.packets) + " packets";
  // An interrupted read stopped where it stopped: its unread tail is not garbage.
  const std::uint64_t skipped = s.skippedBytes - (interrupted ? s.truncatedTailBytes : 0);
  const double fraction = static_cast<double>(skipped) / static_cast<double>(s.bytesRead);
  if (fraction > policy.maxSkippedFraction)
    return octets(skipped) + " of " + std::to_string(s.bytesRead) + " (" + percent(fraction) +
           ") belong to no packet, more than the limit of " + percent(policy.maxSkippedFraction) +
           " (--max-skipped-fraction); " + std::to_string(s.packets) + " packets, " +
           std::to_string(s.resyncs) + " resynchronisations";
  return std::nullopt;
}

std::optional<std::string> rawInputPathProblem(const std::string& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) return "cannot read it: " + std::string(std::strerror(errno));
  if (S_ISDIR(st.st_mode)) return "is a directory, not a raw packet file";
  return std::nullopt;
}

}  // namespace staff::telemetry
