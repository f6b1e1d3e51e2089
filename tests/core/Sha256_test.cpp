// Tests of core/Sha256 against the FIPS 180-2 Appendix B examples and split updates.
#include "core/Sha256.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <random>
#include <string>

namespace staff::core {
namespace {

TEST(Sha256, FipsExamples) {
  // FIPS 180-2 Appendix B.1, B.2, B.3.
  EXPECT_EQ(sha256Hex("abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  EXPECT_EQ(sha256Hex("abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq"),
            "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1");
  EXPECT_EQ(sha256Hex(std::string(1'000'000, 'a')),
            "cdc76e5c9914fb9281a1c7e284d73e67f1809a48a497200e046d39ccc7112cd0");
  EXPECT_EQ(sha256Hex(""), "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
}

TEST(Sha256, SplitUpdatesGiveTheSameDigest) {
  std::mt19937 rng(7);
  std::string data(1000, '\0');
  for (char& c : data) c = static_cast<char>(rng());
  const std::string whole = sha256Hex(data);
  for (std::size_t step : {1u, 3u, 55u, 56u, 63u, 64u, 65u, 999u}) {
    Sha256 h;
    for (std::size_t i = 0; i < data.size(); i += step)
      h.update(std::string_view(data).substr(i, step));
    EXPECT_EQ(h.hex(), whole) << "step " << step;
  }
}

TEST(Sha256, ShaExtensionsGiveThePortableDigest) {
  // kFastest takes the SHA-NI instructions where the processor has them: every length from 0 to
  // 300 octets (0 to 4 blocks and every padding case) and a long message, in split updates too.
  if (!Sha256::hasShaExtensions()) GTEST_LOG_(INFO) << "no SHA extensions here: portable twice";
  std::mt19937 rng(11);
  std::string data(70'000, '\0');
  for (char& c : data) c = static_cast<char>(rng());
  auto digest = [&](std::size_t n, Sha256::Rounds r, std::size_t step) {
    Sha256 h(r);
    for (std::size_t i = 0; i < n; i += step)
      h.update(std::string_view(data).substr(i, std::min(step, n - i)));
    return h.hex();
  };
  for (std::size_t n = 0; n <= 300; ++n)
    ASSERT_EQ(digest(n, Sha256::Rounds::kFastest, 300), digest(n, Sha256::Rounds::kPortable, 300))
        << "length " << n;
  for (std::size_t step : {7u, 64u, 4096u, 70'000u})
    EXPECT_EQ(digest(data.size(), Sha256::Rounds::kFastest, step),
              digest(data.size(), Sha256::Rounds::kPortable, data.size()))
        << "step " << step;
  // The portable rounds on their own still give FIPS 180-2 B.1.
  Sha256 portable(Sha256::Rounds::kPortable);
  portable.update("abc");
  EXPECT_EQ(portable.hex(), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
}

TEST(Sha256, FileDigestEqualsStringDigest) {
  const std::string path = testing::TempDir() + "/sha256_test.bin";
  const std::string data(200'000, 'x');
  std::FILE* f = std::fopen(path.c_str(), "wb");
  ASSERT_NE(f, nullptr);
  std::fwrite(data.data(), 1, data.size(), f);
  std::fclose(f);
  EXPECT_EQ(sha256File(path), sha256Hex(data));
  EXPECT_FALSE(sha256File(path + ".missing").has_value());
}

}  // namespace
}  // namespace staff::core
