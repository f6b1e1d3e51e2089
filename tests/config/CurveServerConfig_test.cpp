// Z85 key text (ZeroMQ RFC 32), written out in staff_config so that reading a configuration does
// not need libzmq; tests/net/Curve_test.cpp checks it against libzmq's own keys.
#include "config/CurveServerConfig.hpp"

#include <gtest/gtest.h>

#include <cstdint>
#include <random>
#include <string>

namespace staff::transport {
namespace {

// RFC 32's example: 86 4F D2 6F B5 59 F7 5B is "HelloWorld"; zero octets are "00000".
TEST(Z85, EncodesTheRfcExample) {
  CurveKey key{};
  const std::uint8_t hello[8] = {0x86, 0x4F, 0xD2, 0x6F, 0xB5, 0x59, 0xF7, 0x5B};
  for (int i = 0; i < 8; ++i) key[i] = hello[i];
  EXPECT_EQ(z85(key), "HelloWorld" + std::string(30, '0'));
  CurveKey back{};
  ASSERT_TRUE(parseZ85Key("HelloWorld" + std::string(30, '0'), back));
  EXPECT_EQ(back, key);
}

TEST(Z85, RoundTripsRandomKeysBitForBit) {
  std::mt19937 rng(17);
  for (int n = 0; n < 200; ++n) {
    CurveKey key{};
    for (auto& b : key) b = static_cast<std::uint8_t>(rng());
    CurveKey back{};
    ASSERT_TRUE(parseZ85Key(z85(key), back));
    EXPECT_EQ(back, key);
  }
  CurveKey ones{};
  ones.fill(0xFF);
  EXPECT_EQ(z85(ones), std::string("%nSc0%nSc0%nSc0%nSc0%nSc0%nSc0%nSc0%nSc0"));
}

TEST(Z85, RejectsWrongLengthForeignCharactersAndOverflow) {
  CurveKey key{};
  EXPECT_FALSE(parseZ85Key(std::string(39, '0'), key));
  EXPECT_FALSE(parseZ85Key(std::string(41, '0'), key));
  EXPECT_FALSE(parseZ85Key("HelloWorld" + std::string(29, '0') + "~", key));  // '~' is not Z85
  EXPECT_FALSE(parseZ85Key("HelloWorld" + std::string(29, '0') + " ", key));
  // "#####" = 84 * (85^4 + ... + 1) = 85^5 - 1 > 2^32 - 1.
  EXPECT_FALSE(parseZ85Key("#####" + std::string(35, '0'), key));
  EXPECT_TRUE(parseZ85Key("%nSc0" + std::string(35, '0'), key));  // 2^32 - 1 exactly
}

}  // namespace
}  // namespace staff::transport
