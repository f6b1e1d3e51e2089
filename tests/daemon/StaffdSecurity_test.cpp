// CURVE on staffd's input and output (issue 8, docs/security.md), with the real staffd process and
// keys from `staff keygen`: an authorised subscriber receives everything, subscribers with another
// key or none receive nothing; an unauthorised pusher's packets are not accepted; a secret key file
// that others can read stops the daemon at start with the file and the fix.
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <algorithm>
#include <csignal>
#include <fstream>

#include "StaffdClients.hpp"
#include "support/TestSupport.hpp"

namespace staff {
namespace {

using namespace std::chrono_literals;
using transport::test::ChildProcess;
using transport::test::TempDir;
using transport::test::waitFor;

constexpr const char* kStaffd = STAFFD_BIN;
constexpr const char* kStaff = STAFF_CLI;

struct Keys {
  std::string pub, secret;  // Z85 text
  std::string pubFile, secretFile;
};

Keys keygen(const TempDir& dir, const std::string& name) {
  ChildProcess p({kStaff, "keygen", "--out", dir.file(name)}, dir.file(name + ".kg.out"),
                 dir.file(name + ".kg.err"));
  EXPECT_EQ(p.wait(30s), 0) << transport::test::readFile(dir.file(name + ".kg.err"));
  Keys k;
  k.pubFile = dir.file(name + ".pub");
  k.secretFile = dir.file(name + ".secret");
  auto keyOf = [](const std::string& path) {
    std::ifstream in(path);
    std::string line;
    while (std::getline(in, line))
      if (!line.empty() && line[0] != '#') return line;
    return std::string();
  };
  k.pub = keyOf(k.pubFile);
  k.secret = keyOf(k.secretFile);
  EXPECT_EQ(k.pub.size(), 40u);
  EXPECT_EQ(k.secret.size(), 40u);
  struct stat st {};
  EXPECT_EQ(::stat(k.secretFile.c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 0777, 0600u) << "staff keygen must write the secret key owner-only";
  return k;
}

std::string curveConfig(const std::string& in, const std::string& out, const Keys& inServer,
                        const Keys& pushClient, const Keys& outServer, const Keys& subClient,
                        std::uint16_t metricsPort = 0) {
  std::ostringstream c;
  c << "inputs { endpoint: \"" << in << "\" kind: PULL curve { secret_key_file: \""
    << inServer.secretFile << "\" allowed_clients: \"" << pushClient.pubFile << "\" } }\n"
    << "transfer_functions { directory: \"" << STAFF_SOURCE_DIR
    << "/config/transfer-functions\" }\n"
    << "spacecraft { id: 1 }\n"
    << "output {\n  endpoint: \"" << out
    << "\"\n  status_interval_s: 0.2\n  curve { secret_key_file: \"" << outServer.secretFile
    << "\" allowed_clients: \"" << subClient.pubFile << "\" }\n}\n"
    << "metrics { address: \"127.0.0.1:" << metricsPort << "\" }\n";
  return c.str();
}

TEST(StaffdSecurity, OnlyAuthorisedClientsPublishAndSubscribe) {
  TempDir dir;
  const Keys inServer = keygen(dir, "in-server"), outServer = keygen(dir, "out-server");
  const Keys pusher = keygen(dir, "pusher"), subscriber = keygen(dir, "subscriber"),
             intruder = keygen(dir, "intruder");
  const std::string in = "tcp://127.0.0.1:" + std::to_string(transport::test::freeLoopbackPort());
  const std::string out = "tcp://127.0.0.1:" + std::to_string(transport::test::freeLoopbackPort());
  const std::string config = dir.file("staffd.textproto");
  const std::uint16_t metricsPort = transport::test::freeLoopbackPort();
  std::ofstream(config) << curveConfig(in, out, inServer, pusher, outServer, subscriber,
                                       metricsPort);
  ChildProcess d({kStaffd, "--config", config}, dir.file("d.out"), dir.file("d.err"));
  auto log = [&] { return transport::test::readFile(dir.file("d.err")); };

  test::CollectingSub good(out, {subscriber.pub, subscriber.secret, outServer.pub});
  test::CollectingSub wrongKey(out, {intruder.pub, intruder.secret, outServer.pub});
  test::CollectingSub plain(out);
  ASSERT_TRUE(waitFor([&] { return good.count("staff.status") > 0; }, 20s)) << log();
  {
    // staff tap as an authorised client: three status messages.
    ChildProcess tap(
        {kStaff, "tap", out, "--topic", "staff.status", "--count", "3", "--curve-server-key",
         outServer.pubFile, "--curve-key", dir.file("subscriber")},
        dir.file("tap.out"), dir.file("tap.err"));
    ASSERT_EQ(tap.wait(30s), 0) << transport::test::readFile(dir.file("tap.err"));
    const std::string lines = transport::test::readFile(dir.file("tap.out"));
    EXPECT_EQ(std::count(lines.begin(), lines.end(), '\n'), 3) << lines;
  }
  EXPECT_NE(log().find("output: CURVE, server public key " + outServer.pub), std::string::npos)
      << log();

  // The intruders send a stream ten days later (it would be decoded as new segments if accepted).
  const auto authorised = transport::test::makeStream(30);
  const auto intruding =
      transport::test::makeStream(30, 800'000'000'000'000'000LL + 864'000'000'000'000LL);
  {
    test::PushClient bad(in, {intruder.pub, intruder.secret, inServer.pub});
    test::PushClient unauthenticated(in);
    for (const auto& p : intruding) {
      bad.trySend(p);
      unauthenticated.trySend(p);
    }
    test::PushClient ok(in, {pusher.pub, pusher.secret, inServer.pub});
    for (const auto& p : authorised) ok.send(p);
    std::uint64_t samples = 0;
    for (const auto& p : authorised) samples += test::scienceSamples(p);
    ASSERT_TRUE(waitFor(
        [&] {
          const auto st = good.payloads("staff.status");
          v1::Status s;
          return !st.empty() && s.ParseFromString(st.back()) && s.spacecraft_size() == 1 &&
                 s.spacecraft(0).samples_decoded() == samples;
        },
        60s))
        << log();
  }
  ASSERT_TRUE(waitFor([&] { return log().find("refused a peer") != std::string::npos; }, 20s))
      << log();
  // The refusals are counted per socket (the wrong-key clients; plain ones fail before ZAP).
  auto refused = [&](const std::string& socket) {
    const std::string body = transport::test::httpGet(metricsPort, "/metrics").body;
    const std::string key = "staff_connections_refused_total{socket=\"" + socket + "\"} ";
    const auto at = body.find(key);
    return at == std::string::npos ? -1.0 : std::stod(body.substr(at + key.size()));
  };
  EXPECT_TRUE(waitFor([&] { return refused("input") >= 1 && refused("output") >= 1; }, 20s))
      << refused("input") << " " << refused("output");
  d.signal(SIGTERM);
  ASSERT_EQ(d.wait(30s), 0) << log();
  std::this_thread::sleep_for(300ms);
  good.stop();
  wrongKey.stop();
  plain.stop();

  // Everything the daemon published reached the authorised subscriber: the final status says what
  // it received (only the authorised packets) and the SR2 blocks cover every sample once.
  v1::Status last;
  ASSERT_TRUE(last.ParseFromString(good.payloads("staff.status").back()));
  EXPECT_TRUE(last.input_done());
  EXPECT_EQ(last.messages_offered(), authorised.size());
  EXPECT_EQ(last.packets_rejected(), 0u);
  std::uint64_t next = 0;
  for (const auto& p : good.payloads("staff.sc1.wf.sr2")) {
    v1::WaveformBlock b;
    ASSERT_TRUE(b.ParseFromString(p));
    EXPECT_EQ(b.header().first_sample_index(), next);
    next += static_cast<std::uint64_t>(b.bx_nt_size());
  }
  EXPECT_EQ(next, last.spacecraft(0).samples_published());
  EXPECT_GT(next, 0u);
  EXPECT_EQ(wrongKey.total(), 0u);
  EXPECT_EQ(plain.total(), 0u);
}

TEST(StaffdSecurity, ReadableSecretKeyIsRefusedAtStart) {
  TempDir dir;
  const Keys server = keygen(dir, "server"), client = keygen(dir, "client");
  const std::string config = dir.file("staffd.textproto");
  std::ofstream(config) << curveConfig(dir.ipc("in"), dir.ipc("out"), server, client, server,
                                       client);
  {
    ChildProcess ok({kStaffd, "--check-config", config}, dir.file("ok.out"), dir.file("ok.err"));
    ASSERT_EQ(ok.wait(30s), 0) << transport::test::readFile(dir.file("ok.err"));
    const std::string text = transport::test::readFile(dir.file("ok.out"));
    EXPECT_NE(text.find("secret_key_file: \"" + server.secretFile + "\""), std::string::npos)
        << text;
    EXPECT_NE(text.find("allowed_clients: \"" + client.pubFile + "\""), std::string::npos) << text;
  }
  ASSERT_EQ(::chmod(server.secretFile.c_str(), 0644), 0);
  for (const char* mode : {"--check-config", "--config"}) {
    ChildProcess bad({kStaffd, mode, config}, dir.file("bad.out"), dir.file("bad.err"));
    EXPECT_EQ(bad.wait(30s), 2) << mode;
    const std::string err = transport::test::readFile(dir.file("bad.err"));
    EXPECT_NE(err.find("staffd.textproto:1:"), std::string::npos)
        << err;  // the input naming the key
    EXPECT_NE(err.find("mode 0644"), std::string::npos) << err;
    EXPECT_NE(err.find("chmod 600 " + server.secretFile), std::string::npos) << err;
  }
}

}  // namespace
}  // namespace staff
