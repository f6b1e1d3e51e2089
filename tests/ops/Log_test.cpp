// Tests of transport/Log: text lines stay key=value parseable, JSON lines are valid objects with
// escaped values, the level filter holds, and the rate limit counts what it suppressed.
#include "ops/Log.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <thread>

namespace staff::transport {
namespace {

TEST(Logger, TextLineQuotesValuesThatNeedIt) {
  Logger log(LogLevel::kInfo, false);
  const std::string line =
      log.format(LogLevel::kWarning, "packet_rejected", {{"reason", "crc"}, {"detail", "a b=c"}});
  EXPECT_NE(line.find(" warning packet_rejected reason=crc detail=\"a b=c\""), std::string::npos)
      << line;
  EXPECT_EQ(line.size() > 24 && line[4] == '-' && line[23] == 'Z', true)
      << line;  // ISO 8601 UTC, ms
}

TEST(Logger, JsonLineEscapes) {
  Logger log(LogLevel::kInfo, true);
  const std::string line = log.format(LogLevel::kError, "x", {{"k", "q\"\\\n\x01"}});
  EXPECT_EQ(line.front(), '{');
  EXPECT_EQ(line.back(), '}');
  EXPECT_NE(line.find("\"level\":\"error\",\"event\":\"x\",\"k\":\"q\\\"\\\\\\n\\u0001\""),
            std::string::npos)
      << line;
}

// issue 16 item 7: numbers are JSON numbers, text stays a string (also text that looks numeric,
// a run id of digits); a NaN, which JSON cannot hold, is the string "NaN".
TEST(Logger, JsonNumbersAreNumbers) {
  Logger log(LogLevel::kInfo, true);
  const std::string line = log.format(LogLevel::kInfo, "stop",
                                      {{"sc", 1},
                                       {"packets", std::uint64_t{18446744073709551615u}},
                                       {"missing", std::int64_t{-25}},
                                       {"uptime_s", 12.5},
                                       {"run_id", "1234567890123456"},
                                       {"nan", std::nan("")}});
  EXPECT_NE(line.find("\"sc\":1,\"packets\":18446744073709551615,\"missing\":-25,\"uptime_s\":12.5,"
                      "\"run_id\":\"1234567890123456\",\"nan\":\"NaN\"}"),
            std::string::npos)
      << line;
  Logger text(LogLevel::kInfo, false);
  EXPECT_NE(text.format(LogLevel::kInfo, "stop", {{"sc", 1}, {"uptime_s", 12.5}})
                .find(" stop sc=1 uptime_s=12.5"),
            std::string::npos);
}

TEST(Logger, LevelFilter) {
  std::FILE* f = std::tmpfile();
  ASSERT_NE(f, nullptr);
  Logger log(LogLevel::kWarning, false, f);
  log.log(LogLevel::kInfo, "hidden");
  log.log(LogLevel::kWarning, "shown");
  std::rewind(f);
  char buf[256] = {};
  const std::size_t n = std::fread(buf, 1, sizeof buf - 1, f);
  std::fclose(f);
  const std::string text(buf, n);
  EXPECT_EQ(text.find("hidden"), std::string::npos);
  EXPECT_NE(text.find("warning shown"), std::string::npos);
}

TEST(Logger, RateLimitCountsSuppressedCalls) {
  Logger log;
  std::uint64_t suppressed = 99;
  EXPECT_TRUE(log.rateLimit("k", std::chrono::hours(1), suppressed));
  EXPECT_EQ(suppressed, 0u);
  for (int i = 0; i < 5; ++i) EXPECT_FALSE(log.rateLimit("k", std::chrono::hours(1), suppressed));
  EXPECT_TRUE(log.rateLimit("other", std::chrono::hours(1), suppressed));  // keys are independent
  EXPECT_TRUE(log.rateLimit("k", std::chrono::nanoseconds(0), suppressed));
  EXPECT_EQ(suppressed, 5u);
}

}  // namespace
}  // namespace staff::transport
