// Regression tests for what fuzz_daemon_config found in the staffd configuration loader.
#include <gtest/gtest.h>

#include <fstream>
#include <string>

#include "transport/DaemonConfig.hpp"
#include "transport/TransportTestSupport.hpp"

namespace staff::transport {
namespace {

// A directory name longer than NAME_MAX (ENAMETOOLONG): std::filesystem::is_directory threw
// filesystem_error, so staffd exited 1 with a bare "filesystem error" instead of the configuration
// error that names the field (found by fuzz_daemon_config, docs/reliability.md).
TEST(ConfigLoader, AnOverlongTransferFunctionDirectoryIsAConfigurationError) {
  test::TempDir dir;
  const std::string path = dir.file("staffd.textproto");
  std::ofstream(path) << "transfer_functions { directory: \"" << std::string(300, 'a') << "\" }\nspacecraft { id: 1 }\n";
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

// A NUL octet inside a quoted value (the escape \0): the error quoted the value, so what() (a C string) ended at
// the NUL and lost the rest of the message, the fix included (found by fuzz_daemon_config after
// about 7.8 M executions, docs/reliability.md). Control octets are now written as \xNN.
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

}  // namespace
}  // namespace staff::transport
