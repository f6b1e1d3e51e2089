// Regression tests for what fuzz_daemon_config found in the staffd configuration loader.
#include <gtest/gtest.h>

#include <fstream>
#include <string>

#include "config/DaemonConfig.hpp"
#include "support/TestSupport.hpp"

namespace staff::transport {
namespace {

// A directory name longer than NAME_MAX (ENAMETOOLONG): std::filesystem::is_directory threw
// filesystem_error, so staffd exited 1 with a bare "filesystem error" instead of the configuration
// error that names the field (found by fuzz_daemon_config, docs/reliability.md).
TEST(ConfigLoader, AnOverlongTransferFunctionDirectoryIsAConfigurationError) {
  test::TempDir dir;
  const std::string path = dir.file("staffd.textproto");
  std::ofstream(path) << "transfer_functions { directory: \"" << std::string(300, 'a')
                      << "\" }\nspacecraft { id: 1 }\n";
  try {
    (void)loadDaemonConfig(path);
    FAIL() << "loaded a configuration whose table directory cannot exist";
  } catch (const ConfigFileError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("transfer_functions.directory"), std::string::npos) << what;
    EXPECT_NE(what.find(":1:"), std::string::npos) << what;  // the line of the field
    EXPECT_NE(what.find("(fix: "), std::string::npos) << what;
  }
}

// A NUL octet inside a quoted value (the escape \0): the error quoted the value, so what() (a C
// string) ended at the NUL and lost the rest of the message, the fix included (found by
// fuzz_daemon_config after about 7.8 M executions, docs/reliability.md). Control octets are now
// written as \xNN.
TEST(ConfigLoader, AControlOctetInAQuotedValueKeepsTheWholeMessage) {
  test::TempDir dir;
  const std::string path = dir.file("staffd.textproto");
  std::ofstream(path) << "transfer_functions { directory: \"/wct\" }\n"
                      << "inputs { endpoint: \"7.\\0n\\ns\\033[2J\" }\n";  // text-format escapes
  try {
    (void)loadDaemonConfig(path);
    FAIL() << "loaded a configuration with an endpoint that is no endpoint";
  } catch (const ConfigFileError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("inputs[0].endpoint"), std::string::npos) << what;
    EXPECT_NE(what.find(":2:"), std::string::npos) << what;
    EXPECT_NE(what.find("'7.\\x00n\\x0As\\x1B[2J'"), std::string::npos) << what;
    EXPECT_NE(what.find("(fix: "), std::string::npos) << what;
    EXPECT_EQ(what.size(), std::string(e.what()).size());
    for (const char ch : what) EXPECT_GE(static_cast<unsigned char>(ch), 0x20) << what;
  }
}

// ICD 8 v1.2: the confirmation count of a time step is configuration; a bad one names the field,
// its line and the fix, a good one is taken (and shown by --check-config's effective config).
TEST(ConfigLoader, TheTimeStepConfirmationCountIsCheckedAndTaken) {
  test::TempDir dir;
  const std::string tables = std::string(STAFF_SOURCE_DIR) + "/config/transfer-functions";
  const std::string path = dir.file("staffd.textproto");
  std::ofstream(path) << "transfer_functions { directory: \"" << tables
                      << "\" }\nspacecraft { id: 1 }\n"
                      << "tracker {\n  time_step_confirm_packets: 65\n}\n";
  try {
    (void)loadDaemonConfig(path);
    FAIL() << "loaded a confirmation count of 65";
  } catch (const ConfigFileError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("tracker.time_step_confirm_packets"), std::string::npos) << what;
    EXPECT_NE(what.find("(fix: use 2"), std::string::npos) << what;
  }
  std::ofstream(path) << "transfer_functions { directory: \"" << tables
                      << "\" }\nspacecraft { id: 1 }\n"
                      << "tracker { time_step_confirm_packets: 5 }\n";
  EXPECT_EQ(loadDaemonConfig(path).tracker.timeStepConfirmPackets, 5);
  std::ofstream(path) << "transfer_functions { directory: \"" << tables
                      << "\" }\nspacecraft { id: 1 }\n";
  const DaemonConfig c = loadDaemonConfig(path);
  EXPECT_EQ(c.tracker.timeStepConfirmPackets, 2);
  EXPECT_NE(effectiveConfigText(c).find("time_step_confirm_packets: 2"), std::string::npos)
      << effectiveConfigText(c);
}

// The science monitors' section (docs/science-monitors.md, "Configuration"): the defaults are
// taken and shown in the effective configuration; every bad value names its field (with the line)
// and the fix; the settings reach the MonitorStage configuration.
TEST(ConfigLoader, TheMonitorsSectionIsCheckedAndTaken) {
  test::TempDir dir;
  const std::string tables = std::string(STAFF_SOURCE_DIR) + "/config/transfer-functions";
  const std::string path = dir.file("staffd.textproto");
  const std::string base =
      "transfer_functions { directory: \"" + tables + "\" }\nspacecraft { id: 1 }\n";
  std::ofstream(path) << base;
  const DaemonConfig d = loadDaemonConfig(path);
  EXPECT_TRUE(d.monitors.stage.xcalEnabled && d.monitors.stage.wavesEnabled &&
              d.monitors.stage.noiseEnabled);
  EXPECT_EQ(d.monitors.stage.xcal.windowsS, (std::vector<double>{3600.0, 86400.0}));
  EXPECT_EQ(d.monitors.stage.xcal.cadenceS, d.output.dcCadenceS);
  EXPECT_EQ(d.monitors.stage.noiseSpectra.nfftHbr, d.output.spectraNfftHbr);
  EXPECT_TRUE(d.monitors.sensitivityFile.empty());
  const std::string text = effectiveConfigText(d);
  for (const char* s :
       {"windows_s: 3600", "windows_s: 86400", "min_b_perp_nt: 5", "nfft: 256", "averages: 8",
        "min_psd_nt2_per_hz: 1e-06", "interval_s: 60", "line_threshold: 10"})
    EXPECT_NE(text.find(s), std::string::npos) << s << "\n" << text;

  std::ofstream(path) << base << "monitors {\n  xcal { windows_s: 600 min_b_perp_nt: 8 }\n"
                      << "  waves { nfft: 128 averages: 4 min_psd_nt2_per_hz: 1e-5 }\n"
                      << "  noise { enabled: false sensitivity_file: \"none.csv\" }\n}\n";
  const DaemonConfig c = loadDaemonConfig(path);
  EXPECT_EQ(c.monitors.stage.xcal.windowsS, std::vector<double>{600.0});
  EXPECT_EQ(c.monitors.stage.xcal.minBPerpNt, 8.0);
  EXPECT_EQ(c.monitors.stage.spectral.nfft, 128);
  EXPECT_EQ(c.monitors.stage.spectral.averages, 4);
  EXPECT_EQ(c.monitors.stage.spectral.minAverages, 3);
  EXPECT_EQ(c.monitors.stage.polarisation.minPsdNt2PerHz, 1e-5);
  EXPECT_FALSE(c.monitors.stage.noiseEnabled);  // off: its missing file is not read

  struct Bad {
    const char* section;
    const char* field;
  };
  for (const Bad& b :
       {Bad{"xcal { min_b_perp_nt: -1 }", "monitors.xcal.min_b_perp_nt"},
        Bad{"xcal { windows_s: 0 }", "monitors.xcal.windows_s"},
        Bad{"waves { nfft: 7 }", "monitors.waves.nfft"},
        Bad{"waves { min_psd_nt2_per_hz: -1 }", "monitors.waves.min_psd_nt2_per_hz"},
        Bad{"noise { interval_s: 1 }", "monitors.noise.interval_s"},
        Bad{"noise { sensitivity_file: \"missing.csv\" }", "monitors.noise.sensitivity_file"}}) {
    std::ofstream(path) << base << "monitors {\n  " << b.section << "\n}\n";
    try {
      (void)loadDaemonConfig(path);
      ADD_FAILURE() << "loaded " << b.section;
    } catch (const ConfigFileError& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find(b.field), std::string::npos) << what;
      EXPECT_NE(what.find("(fix: "), std::string::npos) << what;
      EXPECT_NE(what.find(":4:"), std::string::npos) << what;  // the line of the field
    }
  }
}

}  // namespace
}  // namespace staff::transport
