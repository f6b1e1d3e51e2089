// The executables' identity and defaults (issue 16 items 5 and 8): `staff --version`, `staffd
// --version` with the git commit, `staff help [COMMAND]`, `staffd -h`; the default --config of a
// build-tree executable is the source tree's whatever the current directory; `staffd --replay`
// takes free loopback ports for the output and metrics a configuration does not set.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cctype>
#include <filesystem>
#include <fstream>

#include "support/TestSupport.hpp"

namespace staff::transport {
namespace {

using namespace std::chrono_literals;
using test::ChildProcess;
using test::TempDir;

struct ProcRun {
  std::optional<int> status;
  std::string out, err;
};

// Runs argv to its end in `cwd` (the test's own directory when empty).
ProcRun run(const TempDir& dir, const std::string& name, const std::vector<std::string>& argv,
            const std::string& cwd = "") {
  ProcRun r;
  const auto here = std::filesystem::current_path();
  if (!cwd.empty()) std::filesystem::current_path(cwd);
  {
    ChildProcess p(argv, dir.file(name + ".out"), dir.file(name + ".err"));
    if (!cwd.empty()) std::filesystem::current_path(here);
    r.status = p.wait(60s);
  }
  r.out = test::readFile(dir.file(name + ".out"));
  r.err = test::readFile(dir.file(name + ".err"));
  return r;
}

// "staff|staffd X.Y.Z (git <12 hex>[-dirty]|unknown)\n", checked by hand: std::regex trips GCC 12's
// -Wmaybe-uninitialized inside <regex> in the ASan build (-Werror).
bool digitsThen(const std::string& s, std::size_t& i, char end) {
  const std::size_t start = i;
  while (i < s.size() && std::isdigit(static_cast<unsigned char>(s[i]))) ++i;
  return i > start && i < s.size() && s[i++] == end;
}

bool isVersionLine(const std::string& s) {
  std::size_t i = 0;
  if (s.starts_with("staffd "))
    i = 7;
  else if (s.starts_with("staff "))
    i = 6;
  else
    return false;
  if (!digitsThen(s, i, '.') || !digitsThen(s, i, '.') || !digitsThen(s, i, ' ')) return false;
  std::string rest = s.substr(i);
  if (rest == "(git unknown)\n") return true;
  if (!rest.starts_with("(git ") || rest.size() < 5 + 12 + 2) return false;
  for (std::size_t k = 5; k < 17; ++k)
    if (!std::isxdigit(static_cast<unsigned char>(rest[k])) ||
        std::isupper(static_cast<unsigned char>(rest[k])))
      return false;
  rest = rest.substr(17);
  return rest == ")\n" || rest == "-dirty)\n";
}

// The decimal number right after `key` in s, or "" when key is absent or not followed by digits.
std::string numberAfter(const std::string& s, const std::string& key) {
  const auto at = s.find(key);
  if (at == std::string::npos) return "";
  std::size_t i = at + key.size(), j = i;
  while (j < s.size() && std::isdigit(static_cast<unsigned char>(s[j]))) ++j;
  return s.substr(i, j - i);
}

TEST(Versions, StaffAndStaffdPrintTheVersionAndTheCommit) {
  TempDir dir;
  const ProcRun s = run(dir, "s", {STAFF_CLI, "--version"});
  EXPECT_EQ(s.status, 0) << s.err;
  EXPECT_TRUE(isVersionLine(s.out)) << s.out;
  EXPECT_TRUE(s.out.starts_with("staff ")) << s.out;
  const ProcRun d = run(dir, "d", {STAFFD_BIN, "--version"});
  EXPECT_EQ(d.status, 0) << d.err;
  EXPECT_TRUE(isVersionLine(d.out)) << d.out;
  EXPECT_TRUE(d.out.starts_with("staffd ")) << d.out;
}

TEST(Versions, HelpForms) {
  TempDir dir;
  const ProcRun h = run(dir, "h", {STAFF_CLI, "help"});
  EXPECT_EQ(h.status, 0);
  EXPECT_NE(h.out.find("calibrate"), std::string::npos) << h.out;
  const ProcRun c = run(dir, "c", {STAFF_CLI, "help", "calibrate"});
  EXPECT_EQ(c.status, 0) << c.err;
  EXPECT_TRUE(c.out.starts_with("usage: staff calibrate")) << c.out;
  const ProcRun t = run(dir, "t", {STAFF_CLI, "help", "tap"});  // a staff-net command
  EXPECT_EQ(t.status, 0) << t.err;
  EXPECT_TRUE(t.out.starts_with("usage: staff tap")) << t.out;
  EXPECT_EQ(run(dir, "u", {STAFF_CLI, "help", "nosuch"}).status, 2);
  const ProcRun d = run(dir, "d", {STAFFD_BIN, "-h"});
  EXPECT_EQ(d.status, 0) << d.err;
  EXPECT_TRUE(d.out.starts_with("usage: staffd")) << d.out;
}

// From a directory that holds no config/: staffd and staff calibrate find the source tree's.
TEST(DefaultConfig, BuildTreeExecutablesReadTheSourceConfigFromAnyDirectory) {
  TempDir dir;
  test::writeBytes(dir.file("s.dwp"), test::concatenate(test::makeStream(20)));
  const ProcRun d =
      run(dir, "d", {STAFFD_BIN, "--replay", "s.dwp", "--no-metrics"}, dir.path().string());
  EXPECT_EQ(d.status, 0) << d.err;
  EXPECT_NE(d.err.find("metrics off"), std::string::npos) << d.err;
  const ProcRun c = run(dir, "c", {STAFF_CLI, "calibrate", "s.dwp", "--out", "s.csv", "--quiet"},
                        dir.path().string());
  EXPECT_EQ(c.status, 0) << c.err;
  EXPECT_GT(test::readFile(dir.file("s.csv")).size(), 1000u);
}

// The source tree's configuration sets neither output.endpoint nor metrics.address: a replay
// takes free ports and says so; one that the configuration sets is kept.
TEST(ReplayPorts, UnconfiguredOutputAndMetricsTakeFreePortsConfiguredOnesAreKept) {
  TempDir dir;
  test::writeBytes(dir.file("s.dwp"), test::concatenate(test::makeStream(20)));
  const ProcRun a = run(dir, "a", {STAFFD_BIN, "--replay", dir.file("s.dwp")});
  ASSERT_EQ(a.status, 0) << a.err;
  EXPECT_NE(a.err.find("staffd: replay: output.endpoint and metrics.address not configured: on "
                       "free loopback ports"),
            std::string::npos)
      << a.err;
  const std::string outPort = numberAfter(a.err, "publishing on tcp://127.0.0.1:");
  const std::string metricsPort = numberAfter(a.err, ", metrics on port ");
  ASSERT_FALSE(outPort.empty()) << a.err;
  ASSERT_FALSE(metricsPort.empty()) << a.err;
  EXPECT_NE(outPort, "5556");
  EXPECT_NE(metricsPort, "9464");
  EXPECT_NE(metricsPort, "0");

  const std::string cfg = dir.file("out.textproto");
  std::ofstream(cfg) << "transfer_functions { directory: \"" << STAFF_SOURCE_DIR
                     << "/config/transfer-functions\" }\n"
                     << "spacecraft { id: 1 }\n"
                     << "output { endpoint: \"" << dir.ipc("out") << "\" }\n";
  const ProcRun b = run(dir, "b", {STAFFD_BIN, "--replay", dir.file("s.dwp"), "--config", cfg});
  ASSERT_EQ(b.status, 0) << b.err;
  EXPECT_NE(
      b.err.find("staffd: replay: metrics.address not configured: on free loopback port (below)"),
      std::string::npos)
      << b.err;
  EXPECT_NE(b.err.find("publishing on " + dir.ipc("out")), std::string::npos) << b.err;
}

}  // namespace
}  // namespace staff::transport
