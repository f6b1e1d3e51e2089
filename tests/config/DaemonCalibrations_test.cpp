// Tests of the calibration ids (config/DaemonCalibrations): each spacecraft and rate's id follows
// what that rate's calibration uses (its tables, its parameters) and nothing else; the combined
// id follows every table.
#include "config/DaemonCalibrations.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "support/TestSupport.hpp"

namespace staff::transport {
namespace {

namespace fs = std::filesystem;

// A copy of the shipped tables and a configuration of SC1 and SC2 that reads them.
struct TablesRig {
  test::TempDir dir;
  fs::path tables = dir.path() / "tables";
  TablesRig() {
    fs::copy(fs::path(STAFF_SOURCE_DIR) / "config" / "transfer-functions", tables);
    writeConfig("");
  }
  void writeConfig(const std::string& extra) const {
    std::ofstream(dir.file("staffd.textproto"))
        << "transfer_functions { directory: \"" << tables.string() << "\" }\n"
        << "spacecraft { id: 1 }\nspacecraft { id: 2 }\n"
        << extra;
  }
  DaemonCalibrations load() const {
    return loadDaemonCalibrations(loadDaemonConfig(dir.file("staffd.textproto")));
  }
  // Multiplies the gain of the table's first data row by `factor` (the rest as it was).
  void scaleFirstGain(const std::string& table, double factor) const {
    const std::string path = (tables / table).string();
    std::ifstream in(path);
    std::stringstream out;
    std::string line;
    bool done = false;
    while (std::getline(in, line)) {
      if (!done && !line.empty() && line[0] != '#' && line.rfind("frequency_hz", 0) != 0) {
        const auto a = line.find(','), b = line.find(',', a + 1);
        const double gain = std::stod(line.substr(a + 1, b - a - 1)) * factor;
        std::ostringstream g;
        g.precision(17);
        g << gain;
        line = line.substr(0, a + 1) + g.str() + line.substr(b);
        done = true;
      }
      out << line << "\n";
    }
    ASSERT_TRUE(done) << path;
    in.close();
    std::ofstream(path) << out.str();
  }
};

TEST(CalibrationIds, AChangedNbrTableChangesOnlyThatSpacecraftsNbrId) {
  TablesRig rig;
  const DaemonCalibrations before = rig.load();
  rig.scaleFirstGain("sc1_nbr_x.csv", 1.01);
  const DaemonCalibrations after = rig.load();
  EXPECT_NE(after.ids.at(1).first, before.ids.at(1).first);    // SC1 NBR: its table changed
  EXPECT_EQ(after.ids.at(1).second, before.ids.at(1).second);  // SC1 HBR: reads no NBR table
  EXPECT_EQ(after.ids.at(2), before.ids.at(2));                // SC2: reads none of SC1's
  EXPECT_NE(after.combinedId, before.combinedId);              // the run's id covers every table
}

TEST(CalibrationIds, AChangedHbrTableChangesOnlyThatSpacecraftsHbrId) {
  TablesRig rig;
  const DaemonCalibrations before = rig.load();
  rig.scaleFirstGain("sc2_hbr_z.csv", 0.99);
  const DaemonCalibrations after = rig.load();
  EXPECT_EQ(after.ids.at(2).first, before.ids.at(2).first);
  EXPECT_NE(after.ids.at(2).second, before.ids.at(2).second);
  EXPECT_EQ(after.ids.at(1), before.ids.at(1));
  EXPECT_NE(after.combinedId, before.combinedId);
}

TEST(CalibrationIds, TheRatesSpacecraftAndAxesAreToldApart) {
  TablesRig rig;
  const DaemonCalibrations c = rig.load();
  // The shipped SC1 and SC2 tables may be the same model: the spacecraft is in the id anyway.
  EXPECT_NE(c.ids.at(1).first, c.ids.at(1).second);
  EXPECT_NE(c.ids.at(1).first, c.ids.at(2).first);
  EXPECT_NE(c.ids.at(1).second, c.ids.at(2).second);
  // The same change on another axis is another table set.
  TablesRig x, y;
  x.scaleFirstGain("sc1_nbr_x.csv", 1.01);
  y.scaleFirstGain("sc1_nbr_y.csv", 1.01);
  EXPECT_NE(x.load().ids.at(1).first, y.load().ids.at(1).first);
}

TEST(CalibrationIds, AChangedParameterOfOneRateChangesOnlyThatRatesIds) {
  TablesRig rig;
  const DaemonCalibrations before = rig.load();
  rig.writeConfig("calibration { hbr { min_gain_v_per_nt: 0.002 } }\n");
  const DaemonCalibrations after = rig.load();
  for (const int sc : {1, 2}) {
    EXPECT_EQ(after.ids.at(sc).first, before.ids.at(sc).first) << "SC" << sc;
    EXPECT_NE(after.ids.at(sc).second, before.ids.at(sc).second) << "SC" << sc;
  }
  EXPECT_NE(after.combinedId, before.combinedId);
}

TEST(CalibrationIds, TheSameInputsGiveTheSameIdsWhateverElseIsLoaded) {
  TablesRig a, b;  // two copies of the same tables in two directories
  const DaemonCalibrations ca = a.load(), cb = b.load();
  EXPECT_EQ(ca.ids, cb.ids);
  EXPECT_EQ(ca.combinedId, cb.combinedId);
  // Only SC1's tables loaded (staffd configured with SC1 alone): SC1's ids are the same.
  const DaemonConfig cfg = loadDaemonConfig(a.dir.file("staffd.textproto"));
  const auto sc1Only = calibration::TransferFunctionSet::load(cfg.transferFunctions, {1});
  EXPECT_EQ(rateCalibrationId(cfg.nbr, sc1Only, 1, core::BitRate::kNbr), ca.ids.at(1).first);
  EXPECT_EQ(rateCalibrationId(cfg.hbr, sc1Only, 1, core::BitRate::kHbr), ca.ids.at(1).second);
}

}  // namespace
}  // namespace staff::transport
