// Issue 19 items 6, 7 and 9 with the real staffd: `--check-config` refuses every broken table that
// the start refuses (one validation path), naming transfer_functions.directory and the table;
// a directory or /dev/null as --config, a 300-character or a read-only journal directory are
// configuration errors naming the field, caught by --check-config; --input keeps the inputs'
// CURVE (or, with --insecure-input, drops it with a WARNING); an empty allow-list is refused.
#include <gtest/gtest.h>
#include <sys/mount.h>
#include <sys/stat.h>

#include <csignal>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "reliability/AdversarialSupport.hpp"

namespace staff::adversarial {
namespace {

namespace fs = std::filesystem;

struct ConfigRig {
  TempDir dir;
  std::string tables = dir.file("tables");
  std::string config = dir.file("staffd.textproto");
  ConfigRig() {
    fs::create_directories(tables);
    for (const auto& e :
         fs::directory_iterator(std::string(STAFF_SOURCE_DIR) + "/config/transfer-functions"))
      if (e.path().filename().string().starts_with("sc1_"))
        fs::copy_file(e.path(), fs::path(tables) / e.path().filename());
    write("");
  }
  void write(const std::string& extra) {
    std::ofstream(config) << "inputs { endpoint: \"" << dir.ipc("in") << "\" kind: PULL }\n"
                          << "transfer_functions { directory: \"tables\" }\n"
                          << "spacecraft { id: 1 }\n"
                          << "output { endpoint: \"" << dir.ipc("out") << "\" }\n"
                          << "metrics { address: \"127.0.0.1:0\" }\n"
                          << extra;
  }
  // staffd with `args`; exit status and stderr.
  std::pair<std::optional<int>, std::string> staffd(const std::vector<std::string>& args) {
    std::vector<std::string> a{staffdBin()};
    a.insert(a.end(), args.begin(), args.end());
    ChildProcess p(a, dir.file("d.out"), dir.file("d.err"));
    auto status = p.wait(60s);
    return {status, transport::test::readFile(dir.file("d.err"))};
  }
  std::string table() const { return tables + "/sc1_nbr_x.csv"; }
};

// The shipped table's rows, with `edit` applied to the data rows (index from 0).
std::string editedTable(const std::string& path,
                        const std::function<void(std::vector<std::string>&)>& edit) {
  std::ifstream in(path);
  std::string line, header;
  std::vector<std::string> rows;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    if (header.empty())
      header = line;
    else
      rows.push_back(line);
  }
  edit(rows);
  std::string out = header + "\n";
  for (const auto& r : rows) out += r + "\n";
  return out;
}

TEST(ConfigChecks, CheckConfigRefusesEveryBrokenTableTheStartRefuses) {
  struct Case {
    std::string name;
    std::function<void(ConfigRig&)> breakIt;
    std::string says;
  };
  auto rows = [](std::function<void(std::vector<std::string>&)> edit) {
    return [edit](ConfigRig& r) {
      const std::string text = editedTable(r.table(), edit);
      std::ofstream(r.table()) << text;
    };
  };
  auto setField = [](std::size_t row, int field, const std::string& value) {
    return [=](std::vector<std::string>& rs) {
      std::stringstream ss(rs[row]);
      std::vector<std::string> f(3);
      for (auto& x : f) std::getline(ss, x, ',');
      f[static_cast<std::size_t>(field)] = value;
      rs[row] = f[0] + "," + f[1] + "," + f[2];
    };
  };
  const std::vector<Case> cases = {
      {"NaN gain", rows(setField(100, 1, "nan")), "cannot read"},
      {"NaN phase", rows(setField(100, 2, "nan")), "cannot read"},
      {"zero gain", rows(setField(100, 1, "0")), "frequency and gain must be positive"},
      {"negative gain", rows(setField(100, 1, "-0.05")), "frequency and gain must be positive"},
      {"unsorted frequencies",
       rows([](std::vector<std::string>& rs) { std::swap(rs[100], rs[101]); }),
       "frequencies must be strictly ascending"},
      {"duplicate frequency",
       rows([](std::vector<std::string>& rs) { rs.insert(rs.begin() + 100, rs[100]); }),
       "frequencies must be strictly ascending"},
      {"missing table", [](ConfigRig& r) { fs::remove(r.table()); },
       "cannot open the transfer function file"},
      {"empty table", [](ConfigRig& r) { std::ofstream(r.table(), std::ios::trunc); },
       "no header line"},
      {"header-only table", rows([](std::vector<std::string>& rs) { rs.clear(); }),
       "needs at least two rows"},
      {"a directory as a table",
       [](ConfigRig& r) {
         fs::remove(r.table());
         fs::create_directories(r.table());
       },
       "is not a regular file (a directory?)"},
      {"not covering f_cut to Nyquist", rows([](std::vector<std::string>& rs) {
         std::vector<std::string> keep;
         for (const auto& x : rs)
           if (std::stod(x) >= 1.0 && std::stod(x) <= 5.0) keep.push_back(x);
         rs = keep;
       }),
       "(f_cut to Nyquist)"},
  };
  for (const auto& c : cases) {
    ConfigRig r;
    c.breakIt(r);
    const auto [checkStatus, checkErr] = r.staffd({"--check-config", r.config});
    const auto [startStatus, startErr] = r.staffd({"--config", r.config});
    std::printf("%s: --check-config exit %d, start exit %d: %s", c.name.c_str(),
                checkStatus.value_or(-1), startStatus.value_or(-1), checkErr.c_str());
    EXPECT_EQ(checkStatus, 2) << c.name << "\n" << checkErr;
    EXPECT_EQ(startStatus, 2) << c.name << "\n" << startErr;
    for (const auto& err : {checkErr, startErr}) {
      EXPECT_NE(err.find("transfer_functions.directory: table " + r.table()), std::string::npos)
          << c.name << "\n"
          << err;
      EXPECT_NE(err.find(c.says), std::string::npos) << c.name << "\n" << err;
      EXPECT_EQ(err.find("transfer_function_dir"), std::string::npos) << c.name << "\n"
                                                                      << err;  // no such field
    }
  }
  ConfigRig ok;
  EXPECT_EQ(ok.staffd({"--check-config", ok.config}).first, 0);
}

TEST(ConfigChecks, ADirectoryOrDevNullAsConfigIsAConfigurationError) {
  ConfigRig r;
  // A directory beside the default tables directory (relative to the configuration file): read as
  // an empty configuration, it would start on the defaults.
  fs::create_directory_symlink(std::string(STAFF_SOURCE_DIR) + "/config/transfer-functions",
                               r.dir.file("transfer-functions"));
  fs::create_directories(r.dir.file("conf"));
  for (const std::string& path : {r.dir.file("conf"), std::string("/dev/null")}) {
    for (const char* mode : {"--check-config", "--config"}) {
      std::vector<std::string> args{mode, path};
      if (std::string(mode) == "--config")
        args.insert(args.end(), {"--input", r.dir.ipc("in"), "--metrics", "127.0.0.1:0"});
      const auto [status, err] = r.staffd(args);
      std::printf("%s %s: exit %d: %s", mode, path.c_str(), status.value_or(-1), err.c_str());
      EXPECT_EQ(status, 2) << mode << " " << path << "\n" << err;
      EXPECT_NE(err.find(path + ": --config: is a "), std::string::npos) << err;
      EXPECT_NE(err.find("not a configuration file"), std::string::npos) << err;
    }
  }
}

TEST(ConfigChecks, ALongJournalDirectoryIsAConfigurationErrorNamingTheField) {
  ConfigRig r;
  r.write("journal { directory: \"" + std::string(300, 'j') + "\" }\n");
  for (const char* mode : {"--check-config", "--config"}) {
    const auto [status, err] = r.staffd({mode, r.config});
    std::printf("300-character journal.directory, %s: exit %d: %s", mode, status.value_or(-1),
                err.c_str());
    EXPECT_EQ(status, 2) << mode << "\n" << err;
    EXPECT_NE(err.find("staffd.textproto:6:"), std::string::npos)
        << err;  // the line of the journal section
    EXPECT_NE(err.find("journal.directory"), std::string::npos) << err;
    EXPECT_NE(err.find("300 characters long"), std::string::npos) << err;
    EXPECT_NE(err.find("fix:"), std::string::npos) << err;
  }
}

TEST(ConfigChecks, AReadOnlyJournalDirectoryIsAConfigurationErrorWithTheErrno) {
  std::string why;
  if (!privateMountNamespace(why)) GTEST_SKIP() << "no private mount namespace here: " << why;
  ConfigRig r;
  fs::create_directories(r.dir.file("ro"));
  ScopedTmpfs ro(r.dir.file("ro"), "size=64k", MS_RDONLY);
  if (!ro.ok()) GTEST_SKIP() << "cannot mount a read-only tmpfs: " << ro.error();
  for (const std::string& dir : {std::string("ro"), std::string("ro/journal")}) {
    r.write("journal { directory: \"" + dir + "\" }\n");
    for (const char* mode : {"--check-config", "--config"}) {
      const auto [status, err] = r.staffd({mode, r.config});
      std::printf("read-only journal.directory %s, %s: exit %d: %s", dir.c_str(), mode,
                  status.value_or(-1), err.c_str());
      EXPECT_EQ(status, 2) << mode << "\n" << err;
      EXPECT_NE(err.find("journal.directory"), std::string::npos) << err;
      EXPECT_NE(err.find("is not writable: Read-only file system"), std::string::npos) << err;
      EXPECT_NE(err.find("fix: mount it read-write"), std::string::npos) << err;
    }
  }
}

// Keys from `staff keygen`, as an operator makes them.
struct Keys {
  std::string pub, secret, pubFile, secretFile;
};
Keys keygen(const TempDir& dir, const std::string& name) {
  ChildProcess p({staffBin(), "keygen", "--out", dir.file(name)}, dir.file(name + ".kg.out"),
                 dir.file(name + ".kg.err"));
  EXPECT_EQ(p.wait(30s), 0);
  Keys k{"", "", dir.file(name + ".pub"), dir.file(name + ".secret")};
  auto first = [](const std::string& path) {
    std::ifstream in(path);
    for (std::string l; std::getline(in, l);)
      if (!l.empty() && l[0] != '#') return l;
    return std::string();
  };
  k.pub = first(k.pubFile);
  k.secret = first(k.secretFile);
  return k;
}

TEST(ConfigChecks, InputOverrideKeepsTheConfiguredCurveOrSaysItDropsIt) {
  TempDir dir;
  const Keys server = keygen(dir, "server"), client = keygen(dir, "client");
  const std::string config = dir.file("staffd.textproto");
  const std::string out = dir.ipc("out");
  std::ofstream(config)
      << "inputs { endpoint: \"" << dir.ipc("configured")
      << "\" kind: PULL curve { secret_key_file: \"" << server.secretFile
      << "\" allowed_clients: \"" << client.pubFile << "\" } }\n"
      << "transfer_functions { directory: \"" << STAFF_SOURCE_DIR
      << "/config/transfer-functions\" }\n"
      << "spacecraft { id: 1 }\n"
      // Short kernels: less FFTW planning before ready (this test is about the input).
      << "calibration { nbr { nkern: 256 } hbr { nkern: 2048 } }\n"
      << "output { endpoint: \"" << out << "\" status_interval_s: 0.2 }\n"
      << "metrics { address: \"127.0.0.1:0\" }\n";
  const auto packets = transport::test::makeStream(10);
  std::uint64_t expected = 0;
  for (const auto& p : packets) expected += test::scienceSamples(p);
  // staffd with --input (and `extra`); each sender pushes the packets in turn, and the samples
  // decoded after each are returned (a sender refused by CURVE adds none).
  auto decodedAfter = [&](const std::vector<std::string>& extra,
                          const std::vector<test::ClientCurve>& senders, const std::string& name) {
    const std::string in = "tcp://127.0.0.1:" + std::to_string(transport::test::freeLoopbackPort());
    const std::uint16_t metrics = transport::test::freeLoopbackPort();
    std::vector<std::string> a{staffdBin(),
                               "--config",
                               config,
                               "--input",
                               in,
                               "--metrics",
                               "127.0.0.1:" + std::to_string(metrics)};
    a.insert(a.end(), extra.begin(), extra.end());
    ChildProcess d(a, dir.file(name + ".out"), dir.file(name + ".err"));
    test::CollectingSub sub(out);
    // Ready: the pipelines are planned and the input is read (statuses come before that).
    EXPECT_TRUE(waitFor(
        [&] { return transport::test::httpGet(metrics, "/readyz", 500).status == 200; }, 120s))
        << transport::test::readFile(dir.file(name + ".err"));
    std::vector<std::uint64_t> decoded;
    for (const auto& sender : senders) {
      {
        test::PushClient push(in, sender);
        for (const auto& p : packets) push.trySend(p);
      }
      const std::uint64_t before = decoded.empty() ? 0 : decoded.back();
      waitFor(
          [&] {
            const auto st = lastStatus(sub);
            return st && st->spacecraft_size() == 1 &&
                   st->spacecraft(0).samples_decoded() >= before + expected;
          },
          5s);
      const auto st = lastStatus(sub);
      decoded.push_back(st && st->spacecraft_size() == 1 ? st->spacecraft(0).samples_decoded() : 0);
    }
    d.signal(SIGTERM);
    EXPECT_EQ(d.wait(30s), 0);
    return decoded;
  };
  const test::ClientCurve plainSender{}, authorisedSender{client.pub, client.secret, server.pub};
  const auto kept = decodedAfter({}, {plainSender, authorisedSender}, "kept");
  const auto insecure = decodedAfter({"--insecure-input"}, {plainSender}, "insecure");
  ASSERT_EQ(kept.size(), 2u);
  ASSERT_EQ(insecure.size(), 1u);
  std::printf(
      "--input with CURVE configured: samples decoded after an unauthenticated sender %llu, after "
      "an "
      "authorised one %llu; --insecure-input, after an unauthenticated sender %llu (of %llu sent "
      "each time)\n",
      static_cast<unsigned long long>(kept[0]), static_cast<unsigned long long>(kept[1]),
      static_cast<unsigned long long>(insecure[0]), static_cast<unsigned long long>(expected));
  EXPECT_EQ(kept[0], 0u);
  EXPECT_EQ(kept[1], expected);
  EXPECT_EQ(insecure[0], expected);
  const std::string log = transport::test::readFile(dir.file("insecure.err"));
  EXPECT_NE(log.find("warning insecure_input"), std::string::npos) << log;
}

TEST(ConfigChecks, AnEmptyAllowListIsRefusedAtStart) {
  TempDir dir;
  const Keys server = keygen(dir, "server");
  fs::create_directories(dir.file("clients"));
  const std::string config = dir.file("staffd.textproto");
  std::ofstream(config) << "inputs { endpoint: \"" << dir.ipc("in")
                        << "\" kind: PULL curve { secret_key_file: \"" << server.secretFile
                        << "\" allowed_clients: \"clients\" } }\n"
                        << "transfer_functions { directory: \"" << STAFF_SOURCE_DIR
                        << "/config/transfer-functions\" }\n"
                        << "spacecraft { id: 1 }\n"
                        << "output { endpoint: \"" << dir.ipc("out") << "\" }\n"
                        << "metrics { address: \"127.0.0.1:0\" }\n";
  for (const char* mode : {"--check-config", "--config"}) {
    ChildProcess p({staffdBin(), mode, config}, dir.file("e.out"), dir.file("e.err"));
    EXPECT_EQ(p.wait(30s), 2) << mode;
    const std::string err = transport::test::readFile(dir.file("e.err"));
    std::printf("empty allow-list directory, %s: %s", mode, err.c_str());
    EXPECT_NE(err.find("inputs[0].curve.allowed_clients"), std::string::npos) << err;
    EXPECT_NE(err.find("holds no client key"), std::string::npos) << err;
  }
}

}  // namespace
}  // namespace staff::adversarial
