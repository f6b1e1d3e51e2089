// SIGHUP reload (issue 16 item 3) with the real staffd process: a changed transfer-function table
// applies from the spacecraft's next segment start (CALIBRATION_CHANGE with the old and new ids,
// headers and staff_calibration_info follow, the samples follow the new table: the same as a
// staffd started on it, and half of the old table's output for a table of twice the gain); a
// broken configuration is refused with its file and line and the daemon goes on as it was.
#include <gtest/gtest.h>

#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "StaffdClients.hpp"
#include "pipeline/AnalyticStream.hpp"
#include "support/TestSupport.hpp"

namespace staff {
namespace {

using namespace std::chrono_literals;
using transport::test::ChildProcess;
using transport::test::TempDir;
using transport::test::waitFor;
using cd = std::complex<double>;

// 60 s of NBR with a spin tone and a wave; the attitude from the start.
pipeline::testing::StreamOut nbrStream() {
  pipeline::testing::StreamSpec spec;
  spec.segments = {{core::BitRate::kNbr, 60.0, 0.0}};
  spec.tones = {{Eigen::Vector3cd(cd(25, 0), cd(-10, 0), cd(5, 0)), 0.0},
                {Eigen::Vector3cd(cd(0, 2), cd(1, 0), cd(-1, 1)), 1.3}};
  const frames::FrameChain chain{frames::FrameChainConfig{}};
  return pipeline::testing::makeStream(spec, chain);
}

// sc1's NBR tables with every gain multiplied by `factor` (the phases as they were).
void scaleNbrGains(const std::string& dir, double factor) {
  for (const char axis : {'x', 'y', 'z'}) {
    const std::string path = dir + "/sc1_nbr_" + axis + ".csv";
    std::ifstream in(path);
    std::stringstream out;
    bool header = false;
    for (std::string line; std::getline(in, line);) {
      if (line.empty() || line[0] == '#' || !header) {
        header = header || (!line.empty() && line[0] != '#');
        out << line << "\n";
        continue;
      }
      double f = 0, g = 0, ph = 0;
      ASSERT_EQ(std::sscanf(line.c_str(), "%lf,%lf,%lf", &f, &g, &ph), 3) << line;
      char row[128];
      std::snprintf(row, sizeof row, "%.17g,%.17g,%.17g", f, g * factor, ph);
      out << row << "\n";
    }
    in.close();
    std::ofstream(path) << out.str();
  }
}

struct Rig {
  TempDir dir;
  std::string in = dir.ipc("in"), out = dir.ipc("out");
  std::string config = dir.file("staffd.textproto");
  std::string tables = dir.file("tf");
  std::uint16_t metricsPort = transport::test::freeLoopbackPort();
  explicit Rig(double gainFactor = 1.0) {
    std::filesystem::copy(STAFF_SOURCE_DIR "/config/transfer-functions", tables);
    if (gainFactor != 1.0) scaleNbrGains(tables, gainFactor);
    writeConfig("status_interval_s: 0.2");
  }
  void writeConfig(const std::string& output, const std::string& extra = "") {
    std::ofstream(config) << "inputs { endpoint: \"" << in << "\" kind: PULL }\n"
                          << "transfer_functions { directory: \"tf\" }\n"
                          << "spacecraft { id: 1 }\n"
                          << "tracker { reorder_timeout_s: 1 idle_flush_s: 2 }\n"
                          << "output { endpoint: \"" << out << "\" " << output << " }\n"
                          << "metrics { address: \"127.0.0.1:" << metricsPort << "\" }\n"
                          << extra;
  }
  std::unique_ptr<ChildProcess> start() {
    return std::make_unique<ChildProcess>(std::vector<std::string>{STAFFD_BIN, "--config", config},
                                          dir.file("d.out"), dir.file("d.err"));
  }
  std::string log() { return transport::test::readFile(dir.file("d.err")); }
  void push(const pipeline::testing::StreamOut& s, std::size_t from, std::size_t to) {
    test::PushClient p(in);
    for (std::size_t i = from; i < to; ++i) p.send(s.packets[i]);
  }
  // The value of a series whose labels contain `labels` (-1: none).
  double metric(const std::string& name, const std::string& labels) {
    std::istringstream body(transport::test::httpGet(metricsPort, "/metrics").body);
    for (std::string line; std::getline(body, line);)
      if (line.starts_with(name + "{") && line.find(labels) != std::string::npos)
        return std::stod(line.substr(line.rfind(' ') + 1));
    return -1.0;
  }
};

// What a subscriber received of sc1: SR2 samples and the calibration id of each, by sample
// index; the events.
struct Output {
  std::vector<Eigen::Vector3d> b;
  std::vector<std::string> calibrationId;
  std::vector<v1::Event> events;
};

Output collect(test::CollectingSub& sub) {
  Output o;
  std::optional<std::uint64_t> last;
  for (const auto& p : sub.payloads("staff.sc1.wf.sr2")) {
    v1::WaveformBlock w;
    if (!w.ParseFromString(p) || (last && w.header().sequence() == *last)) continue;
    last = w.header().sequence();
    EXPECT_EQ(w.header().first_sample_index(), o.b.size());
    for (int i = 0; i < w.bx_nt_size(); ++i) {
      o.b.emplace_back(w.bx_nt(i), w.by_nt(i), w.bz_nt(i));
      o.calibrationId.push_back(w.header().calibration_id());
    }
  }
  for (const auto& e : test::parseAll<v1::Event>(sub.payloads("staff.sc1.event")))
    o.events.push_back(e);
  return o;
}

bool published(test::CollectingSub& sub, std::uint64_t samples) {
  std::uint64_t got = 0;
  for (const auto& p : sub.payloads("staff.sc1.wf.sr2")) {
    v1::WaveformBlock b;
    if (b.ParseFromString(p)) got += static_cast<std::uint64_t>(b.bx_nt_size());
  }
  return got >= samples;
}

struct RunResult {
  Output output;
  std::string log;
};

// Part one, silence (its segment ends at the idle flush), `between` (a reload), part two.
RunResult runTwoParts(Rig& rig, const pipeline::testing::StreamOut& s, std::size_t cut,
                      std::uint64_t firstPart, const std::function<void(ChildProcess&)>& between) {
  auto d = rig.start();
  test::CollectingSub sub(rig.out);
  EXPECT_TRUE(waitFor([&] { return sub.count("staff.status") > 0; }, 30s)) << rig.log();
  rig.push(s, 0, cut);
  EXPECT_TRUE(waitFor([&] { return published(sub, firstPart); }, 60s)) << rig.log();
  between(*d);
  rig.push(s, cut, s.packets.size());
  EXPECT_TRUE(waitFor([&] { return published(sub, s.samples); }, 60s)) << rig.log();
  std::this_thread::sleep_for(300ms);
  sub.stop();
  d->signal(SIGTERM);
  EXPECT_EQ(d->wait(30s), 0);
  return {collect(sub), rig.log()};
}

std::size_t cutAfter(const pipeline::testing::StreamOut& s, std::uint64_t samples,
                     std::uint64_t& taken) {
  std::size_t cut = 0;
  for (taken = 0; cut < s.packets.size() && taken < samples; ++cut)
    taken += test::scienceSamples(s.packets[cut]);
  return cut;
}

double maxAbs(const std::vector<Eigen::Vector3d>& v) {
  double m = 0;
  for (const auto& x : v) m = std::max(m, x.cwiseAbs().maxCoeff());
  return m;
}

TEST(StaffdReload, AChangedTableAppliesFromTheNextSegmentAndTheSamplesFollowIt) {
  const auto stream = nbrStream();
  std::uint64_t firstPart = 0;
  const std::size_t cut = cutAfter(stream, 30 * 25, firstPart);

  Rig rig;  // the shipped tables, then twice their NBR gain by SIGHUP between the two parts
  const RunResult reloaded = runTwoParts(rig, stream, cut, firstPart, [&](ChildProcess& d) {
    scaleNbrGains(rig.tables, 2.0);
    rig.writeConfig("status_interval_s: 0.3");  // a setting that cannot change live
    d.signal(SIGHUP);
    EXPECT_TRUE(waitFor([&] { return rig.metric("staff_config_reloads_total", "ok") == 1.0; }, 30s))
        << rig.log();
  });
  Rig direct(2.0);  // a staffd started on the doubled tables, the same input
  const RunResult reference = runTwoParts(direct, stream, cut, firstPart, [](ChildProcess&) {});

  const Output& r = reloaded.output;
  const Output& c = reference.output;
  ASSERT_EQ(r.b.size(), stream.samples);
  ASSERT_EQ(c.b.size(), stream.samples);
  const std::string oldId = r.calibrationId.front(), newId = c.calibrationId.front();
  EXPECT_NE(oldId, newId);
  // The header's id switches exactly at the second segment's first sample.
  for (std::uint64_t i = 0; i < stream.samples; ++i)
    ASSERT_EQ(r.calibrationId[i], i < firstPart ? oldId : newId) << "sample " << i;
  // CALIBRATION_CHANGE right after the second SEGMENT_START: NBR's from the old id to the new, and
  // none for HBR: its id covers only the tables and parameters it calibrates with, and no HBR
  // table changed.
  int changes = 0, nbrChanges = 0;
  for (std::size_t k = 0; k < r.events.size(); ++k) {
    const v1::Event& e = r.events[k];
    if (e.kind() != v1::CALIBRATION_CHANGE) continue;
    ++changes;
    EXPECT_EQ(e.header().first_sample_index(), firstPart);
    EXPECT_NE(e.previous_calibration_id(), e.calibration_id());
    ASSERT_GT(k, 0u);
    EXPECT_TRUE(r.events[k - 1].kind() == v1::SEGMENT_START ||
                r.events[k - 1].kind() == v1::CALIBRATION_CHANGE);
    if (e.reason() != "nbr") continue;
    ++nbrChanges;
    EXPECT_EQ(e.previous_calibration_id(), oldId);
    EXPECT_EQ(e.calibration_id(), newId);
  }
  EXPECT_EQ(nbrChanges, 1);
  EXPECT_EQ(changes, 1);
  EXPECT_EQ(c.events.end(), std::find_if(c.events.begin(), c.events.end(), [](const auto& e) {
              return e.kind() == v1::CALIBRATION_CHANGE;
            }));
  // The samples follow the table: the second segment as from the new table's staffd (the same
  // arithmetic: equal up to the FFT rounding, 1e-12 of the largest value), the first segment
  // twice the new table's (the gain doubled), up to the rounding of the table's interpolation.
  const double scale = maxAbs(c.b);
  for (std::uint64_t i = 0; i < stream.samples; ++i) {
    if (i < firstPart)
      ASSERT_LT((r.b[i] - 2.0 * c.b[i]).cwiseAbs().maxCoeff(), 1e-9 * scale) << "sample " << i;
    else
      ASSERT_LT((r.b[i] - c.b[i]).cwiseAbs().maxCoeff(), 1e-12 * scale) << "sample " << i;
  }
  EXPECT_NE(reloaded.log.find("reload_not_live"), std::string::npos) << reloaded.log;
  EXPECT_NE(reloaded.log.find("output"), std::string::npos);
  EXPECT_NE(reloaded.log.find("calibration_change"), std::string::npos) << reloaded.log;
}

TEST(StaffdReload, ABrokenConfigurationIsRefusedWithItsLineAndTheDaemonGoesOn) {
  const auto stream = nbrStream();
  std::uint64_t firstPart = 0;
  const std::size_t cut = cutAfter(stream, 30 * 25, firstPart);
  Rig rig;
  std::string idBefore, idAfter;
  const RunResult run = runTwoParts(rig, stream, cut, firstPart, [&](ChildProcess& d) {
    scaleNbrGains(rig.tables, 2.0);  // would change the calibration, were the file valid
    rig.writeConfig("status_interval_s: 0.2", "queues { packets_per_spacecraft: 3 }\n");
    d.signal(SIGHUP);
    EXPECT_TRUE(
        waitFor([&] { return rig.metric("staff_config_reloads_total", "failed") == 1.0; }, 30s))
        << rig.log();
    EXPECT_EQ(rig.metric("staff_config_reloads_total", "ok"), 0.0);
    EXPECT_TRUE(d.running());
  });
  const Output& o = run.output;
  ASSERT_EQ(o.b.size(), stream.samples);  // it kept publishing
  for (const auto& id : o.calibrationId) ASSERT_EQ(id, o.calibrationId.front());
  for (const auto& e : o.events) EXPECT_NE(e.kind(), v1::CALIBRATION_CHANGE);
  // The log names the file, its line (7: the queues line) and the field.
  EXPECT_NE(run.log.find("reload_failed"), std::string::npos) << run.log;
  EXPECT_NE(run.log.find("staffd.textproto:7:"), std::string::npos) << run.log;
  EXPECT_NE(run.log.find("queues.packets_per_spacecraft"), std::string::npos) << run.log;
}

}  // namespace
}  // namespace staff
