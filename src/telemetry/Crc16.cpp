// CRC-16/CCITT-FALSE, table driven: eight octets per step (slicing by 8), the running CRCs four
// at a time.
#include "telemetry/Crc16.hpp"

#include <array>
#include <cstddef>

namespace staff::telemetry {
namespace {

constexpr std::array<std::uint16_t, 256> makeTable() {
  std::array<std::uint16_t, 256> t{};
  for (unsigned i = 0; i < 256; ++i) {
    std::uint16_t c = static_cast<std::uint16_t>(i << 8);
    for (int b = 0; b < 8; ++b) {
      c = static_cast<std::uint16_t>((c & 0x8000) ? (c << 1) ^ 0x1021 : (c << 1));
    }
    t[i] = c;
  }
  return t;
}
constexpr auto kTable = makeTable();

// kSlices[k][b]: the CRC register contribution of octet b followed by k zero octets (k = 0 .. 7),
// so that eight octets fold into the register with eight independent look-ups.
constexpr std::array<std::array<std::uint16_t, 256>, 8> makeSlices() {
  std::array<std::array<std::uint16_t, 256>, 8> t{};
  t[0] = kTable;
  for (std::size_t k = 1; k < 8; ++k)
    for (unsigned i = 0; i < 256; ++i)
      t[k][i] = static_cast<std::uint16_t>((t[k - 1][i] << 8) ^ kTable[t[k - 1][i] >> 8]);
  return t;
}
constexpr auto kSlices = makeSlices();

// a * b mod the generator x^16 + x^12 + x^5 + 1 (polynomials over GF(2), 16-bit residues).
constexpr std::uint16_t mulMod(std::uint16_t a, std::uint16_t b) {
  std::uint16_t r = 0;
  for (int bit = 15; bit >= 0; --bit) {
    r = static_cast<std::uint16_t>((r & 0x8000) ? (r << 1) ^ 0x1021 : (r << 1));
    if ((a >> bit) & 1) r ^= b;
  }
  return r;
}

// kPow[j] = x^(8 * 2^j) mod the generator.
constexpr std::array<std::uint16_t, 64> makePowers() {
  std::array<std::uint16_t, 64> p{};
  p[0] = 0x0100;  // x^8
  for (std::size_t j = 1; j < p.size(); ++j) p[j] = mulMod(p[j - 1], p[j - 1]);
  return p;
}
constexpr auto kPow = makePowers();

}  // namespace

std::uint16_t crc16CcittFalse(std::span<const std::uint8_t> data, std::uint16_t crc) {
  // The register (16 bits) overlaps the first two octets of each group of eight; the other six
  // enter only through their own look-ups (the CRC is linear). 2.5 % of a staff calibration
  // octet by octet.
  const std::uint8_t* p = data.data();
  std::size_t n = data.size();
  for (; n >= 8; n -= 8, p += 8) {
    crc = static_cast<std::uint16_t>(kSlices[7][((crc >> 8) ^ p[0]) & 0xFF] ^
                                     kSlices[6][(crc ^ p[1]) & 0xFF] ^ kSlices[5][p[2]] ^
                                     kSlices[4][p[3]] ^ kSlices[3][p[4]] ^ kSlices[2][p[5]] ^
                                     kSlices[1][p[6]] ^ kSlices[0][p[7]]);
  }
  for (const std::uint8_t byte : std::span<const std::uint8_t>(p, n)) {
    crc = static_cast<std::uint16_t>((crc << 8) ^ kTable[((crc >> 8) ^ byte) & 0xFF]);
  }
  return crc;
}

void crc16Running(std::span<const std::uint8_t> data, std::uint16_t crc, std::uint16_t* out) {
  // Four octets per step of the register (slicing by 4: one look-up stage on the dependency chain
  // instead of four); the three CRCs inside the step come from the register at its start by
  // slicing by 1, 2 and 3, off the chain. The same values as octet by octet (the CRC is linear;
  // Crc16.RunningCrcsEqualTheOctetLoop). The octet loop was 2.6 % of a `staff calibrate`.
  const std::uint8_t* p = data.data();
  std::size_t n = data.size();
  for (; n >= 4; n -= 4, p += 4, out += 4) {
    const unsigned i0 = ((crc >> 8) ^ p[0]) & 0xFF, i1 = (crc ^ p[1]) & 0xFF;
    out[0] = static_cast<std::uint16_t>((crc << 8) ^ kTable[i0]);
    out[1] = static_cast<std::uint16_t>(kSlices[1][i0] ^ kSlices[0][i1]);
    out[2] = static_cast<std::uint16_t>(kSlices[2][i0] ^ kSlices[1][i1] ^ kSlices[0][p[2]]);
    crc = static_cast<std::uint16_t>((kSlices[3][i0] ^ kSlices[2][i1]) ^
                                     (kSlices[1][p[2]] ^ kSlices[0][p[3]]));
    out[3] = crc;
  }
  for (const std::uint8_t byte : std::span<const std::uint8_t>(p, n)) {
    crc = static_cast<std::uint16_t>((crc << 8) ^ kTable[((crc >> 8) ^ byte) & 0xFF]);
    *out++ = crc;
  }
}

std::uint16_t crc16AfterZeros(std::uint16_t crc, std::size_t n) {
  for (std::size_t j = 0; n != 0; ++j, n >>= 1) {
    if (n & 1) crc = mulMod(crc, kPow[j]);
  }
  return crc;
}

}  // namespace staff::telemetry
