// SHA-256 (FIPS 180-4): fingerprints of input files and transfer-function tables in product files.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

namespace staff::core {

// Incremental SHA-256. Stores the chaining state (8 words), a partial 64-octet block and the
// message length. Whole blocks go through the processor's SHA extensions (x86 SHA-NI) when it
// has them, else through the portable FIPS 180-4 rounds (the same digest: tests/core compares
// the two). Not thread-safe; cheap to copy.
class Sha256 {
 public:
  enum class Rounds { kFastest, kPortable };  // kPortable: never the SHA extensions
  explicit Sha256(Rounds rounds = Rounds::kFastest);
  // Whether this processor has the SHA extensions that kFastest uses.
  static bool hasShaExtensions();
  void update(const void* data, std::size_t n);
  void update(std::string_view s) { update(s.data(), s.size()); }
  // The digest of everything given so far (the object may not be updated afterwards).
  std::array<std::uint8_t, 32> finish();
  // Lower-case hex of finish().
  std::string hex();

 private:
  void blocks(const std::uint8_t* p, std::size_t count);  // count whole 64-octet blocks
  void block(const std::uint8_t* p);                      // one block, portable rounds

  std::array<std::uint32_t, 8> h_;    // chaining state H0..H7
  std::array<std::uint8_t, 64> buf_;  // partial block
  std::size_t fill_ = 0;              // octets in buf_
  std::uint64_t length_ = 0;          // message octets so far
  bool shaNi_ = false;                // whole blocks through the SHA extensions
};

// Hex SHA-256 of a string.
std::string sha256Hex(std::string_view data);
// Hex SHA-256 of a file's content; nullopt when it cannot be read.
std::optional<std::string> sha256File(const std::string& path);

}  // namespace staff::core
