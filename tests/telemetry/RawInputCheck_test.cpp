// Tests of telemetry/RawInputCheck (issue 14 item 5, issue 19 items 4 and 11): the verdict on what
// a raw packet input held, the description of what a wrong input looks like, and the reader's
// give-up on an input with no packet in its first 64 KiB.
#include "telemetry/RawInputCheck.hpp"

#include <gtest/gtest.h>

#include <random>
#include <sstream>

#include "core/Error.hpp"
#include "telemetry/PacketEncoder.hpp"

namespace staff::telemetry {
namespace {

std::span<const std::uint8_t> bytesOf(const std::string& s) {
  return {reinterpret_cast<const std::uint8_t*>(s.data()), s.size()};
}

std::string packets(int count) {
  std::string out;
  std::vector<std::uint16_t> x(25, 30000), y(25, 31000), z(25, 32000);
  for (int i = 0; i < count; ++i) {
    ScienceHeader h;
    h.apid = 0x101;
    h.sequenceCount = static_cast<std::uint16_t>(i);
    h.t0 = i * 1'000'000'000LL;
    const auto p = encodeSciencePacket(h, {x, y, z});
    out.append(p.begin(), p.end());
  }
  return out;
}

// Reads `input` to its end and judges it, as the tools do.
std::optional<std::string> judge(const std::string& input, RawInputPolicy policy = {}) {
  std::istringstream in(input);
  RawFileReader reader(in, RawInputPolicy::kSniffBytes);
  std::span<const std::uint8_t> p;
  std::uint64_t off = 0;
  std::uint64_t n = 0;
  while (reader.next(p, off)) ++n;
  RawInputReport r{reader.stats(), reader.head(), n, reader.gaveUp(), RawInputEnd::kComplete};
  return rawInputProblem(r, policy);
}

TEST(RawInputCheck, DescribesWhatAWrongInputLooksLike) {
  EXPECT_EQ(describeContent(bytesOf(std::string(100, '\0'))), "zero octets only (0x00)");
  EXPECT_EQ(describeContent(bytesOf(std::string(100, '\xFF'))), "one octet repeated (0xFF)");
  EXPECT_EQ(describeContent(bytesOf("t_s,x_v,y_v,z_v\n0,1,2,3\n0.04,1,2,3\n")),
            "CSV text (first line 't_s,x_v,y_v,z_v')");
  EXPECT_EQ(describeContent(bytesOf("{\"a\": 1}\n")), "JSON text (first line '{\"a\": 1}')");
  EXPECT_EQ(describeContent(bytesOf("hello, world\nno commas here\n")),
            "text (first line 'hello, world')");
  EXPECT_EQ(describeContent(bytesOf(std::string("\x1F\x8B\x08\x00zzzz", 8))),
            "gzip-compressed data");
  EXPECT_EQ(describeContent(bytesOf(std::string("\x7F"
                                                "ELF\x02\x01",
                                                6))),
            "an ELF executable or library");
  std::string noise(4096, '\0');
  std::mt19937 rng(3);
  for (auto& c : noise) c = static_cast<char>(rng());
  EXPECT_NE(describeContent(bytesOf(noise)).find("random-looking binary data ("), std::string::npos)
      << describeContent(bytesOf(noise));
  EXPECT_EQ(describeContent({}), "nothing (0 octets)");
}

TEST(RawInputCheck, AcceptsPacketsAndRefusesWhatIsNot) {
  EXPECT_EQ(judge(packets(20)), std::nullopt);
  EXPECT_EQ(judge(""), "the input is empty (0 octets): no packet");
  const auto csv = judge("t_s,x_v\n" + std::string(70000, '1') + "\n");
  ASSERT_TRUE(csv);
  EXPECT_NE(csv->find("no CCSDS packet found in the first 64 KiB; this looks like text"),
            std::string::npos)
      << *csv;
  const auto small = judge("t_s,x_v,y_v\n1,2,3\n4,5,6\n");
  ASSERT_TRUE(small);
  EXPECT_NE(small->find("no CCSDS packet in its 24 octets; this looks like CSV text"),
            std::string::npos)
      << *small;
}

TEST(RawInputCheck, ACutPacketAtTheEndIsAnErrorUnlessCutEndsAreExpected) {
  std::string cut = packets(20);
  cut.resize(cut.size() - 30);
  const auto problem = judge(cut);
  ASSERT_TRUE(problem);
  EXPECT_NE(problem->find("it ends inside a packet: the last"), std::string::npos) << *problem;
  RawInputPolicy ranges;
  ranges.cutEndsAllowed = true;
  EXPECT_EQ(judge(cut, ranges), std::nullopt);
  // Fewer octets than a primary header after the last packet: garbage, not a cut packet.
  EXPECT_EQ(judge(packets(20) + std::string(3, '\0')), std::nullopt);
}

TEST(RawInputCheck, TooMuchGarbageIsWrongInputAtAConfigurableFraction) {
  const std::string good = packets(20);
  const std::string input = good + std::string(good.size() / 2, '\0');  // a third of it garbage
  const auto problem = judge(input);
  ASSERT_TRUE(problem);
  EXPECT_NE(problem->find("belong to no packet, more than the limit of 10.0%"), std::string::npos)
      << *problem;
  RawInputPolicy lenient;
  lenient.maxSkippedFraction = 0.5;
  EXPECT_EQ(judge(input, lenient), std::nullopt);
  lenient.maxSkippedFraction = 1.5;
  EXPECT_THROW(lenient.validate(), core::ConfigError);
}

TEST(RawInputCheck, NoValidPacketAndInterruptedReads) {
  RawInputReport r;
  r.stats.bytesRead = 1000;
  r.stats.packets = 5;
  r.validPackets = 0;
  EXPECT_EQ(rawInputProblem(r, {}),
            "none of its 5 packets is valid (each one was rejected: CRC, header or content)");
  RawInputReport stopped;
  stopped.end = RawInputEnd::kInterrupted;
  EXPECT_EQ(rawInputProblem(stopped, {}), "stopped before any octet was read: no packet");
  // Interrupted: what was not read yet (a cut tail at the stop) is not garbage.
  RawInputReport part;
  part.end = RawInputEnd::kInterrupted;
  part.stats = {1000, 8, 200, 1, 200, 0};
  part.validPackets = 8;
  EXPECT_EQ(rawInputProblem(part, {}), std::nullopt);
}

TEST(RawInputCheck, TheReaderGivesUpOnAnEndlessInputWithoutPackets) {
  const std::string zeros(16 << 20, '\0');  // 16 MiB: the reader must stop long before
  std::istringstream in(zeros);
  RawFileReader reader(in, RawInputPolicy::kSniffBytes);
  std::span<const std::uint8_t> p;
  std::uint64_t off = 0;
  EXPECT_FALSE(reader.next(p, off));
  EXPECT_TRUE(reader.gaveUp());
  EXPECT_GE(reader.stats().skippedBytes, RawInputPolicy::kSniffBytes);
  EXPECT_LE(reader.stats().bytesRead, 4 * RawInputPolicy::kSniffBytes);
  EXPECT_EQ(reader.head().size(), RawFileReader::kHeadBytes);
  // Without the limit (the default) a garbage prefix of any length is skipped to the packets.
  const std::string late = std::string(200000, '\0') + packets(3);
  std::istringstream in2(late);
  RawFileReader patient(in2);
  std::uint64_t n = 0;
  while (patient.next(p, off)) ++n;
  EXPECT_EQ(n, 3u);
  EXPECT_FALSE(patient.gaveUp());
}

}  // namespace
}  // namespace staff::telemetry
