// Tests of the control section of the staffd configuration (config/ControlConfig, DaemonConfig):
// off by default, an endpoint taken, bad values refused naming the field, its line and the fix.
#include "config/ControlConfig.hpp"

#include <gtest/gtest.h>

#include <fstream>

#include "config/DaemonConfig.hpp"
#include "core/Error.hpp"
#include "support/TestSupport.hpp"

namespace staff::transport {
namespace {

std::string withTables(const std::string& rest) {
  return "transfer_functions { directory: \"" + std::string(STAFF_SOURCE_DIR) +
         "/config/transfer-functions\" }\nspacecraft { id: 1 }\n" + rest;
}

// The error loading `text` gives, empty when it loads.
std::string loadError(const std::string& text, DaemonConfig* loaded = nullptr) {
  test::TempDir dir;
  const std::string path = dir.file("staffd.textproto");
  std::ofstream(path) << text;
  try {
    DaemonConfig c = loadDaemonConfig(path);
    if (loaded) *loaded = c;
    return "";
  } catch (const ConfigFileError& e) {
    return e.what();
  }
}

TEST(ControlConfig, OffByDefault) {
  DaemonConfig c;
  ASSERT_EQ(loadError(withTables(""), &c), "");
  EXPECT_FALSE(c.control.enabled());
  EXPECT_EQ(effectiveConfigText(c).find("control"), std::string::npos);
}

TEST(ControlConfig, AnEndpointIsTakenAndShownInTheEffectiveConfiguration) {
  DaemonConfig c;
  ASSERT_EQ(loadError(withTables("control { endpoint: \"tcp://127.0.0.1:5557\" }\n"), &c), "");
  EXPECT_TRUE(c.control.enabled());
  EXPECT_EQ(c.control.endpoint, "tcp://127.0.0.1:5557");
  EXPECT_FALSE(c.control.curve.enabled);
  EXPECT_NE(effectiveConfigText(c).find("tcp://127.0.0.1:5557"), std::string::npos);
}

TEST(ControlConfig, BadValuesNameTheFieldItsLineAndTheFix) {
  std::string e = loadError(withTables("control { endpoint: \"udp://x:1\" }\n"));
  EXPECT_NE(e.find("control.endpoint"), std::string::npos) << e;
  EXPECT_NE(e.find(":3:"), std::string::npos) << e;
  EXPECT_NE(e.find("(fix: "), std::string::npos) << e;
  e =
      loadError(withTables("output { endpoint: \"tcp://127.0.0.1:7000\" }\n"
                           "control { endpoint: \"tcp://127.0.0.1:7000\" }\n"));
  EXPECT_NE(e.find("control.endpoint"), std::string::npos) << e;
  EXPECT_NE(e.find("output.endpoint too"), std::string::npos) << e;
  e = loadError(
      withTables("control { curve { secret_key_file: \"k\" allowed_clients: \"a\" } }\n"));
  EXPECT_NE(e.find("control.curve"), std::string::npos) << e;
  // CURVE with a key file that is not there: the loader names the key field.
  e =
      loadError(withTables("control { endpoint: \"tcp://127.0.0.1:5557\" curve { "
                           "secret_key_file: \"missing.secret\" allowed_clients: \"keys\" } }\n"));
  EXPECT_NE(e.find("control.curve.secret_key_file"), std::string::npos) << e;
}

TEST(ControlConfig, ValidateAlone) {
  ControlConfig c;
  EXPECT_NO_THROW(c.validate());
  c.endpoint = "ipc:///run/staff/control";
  EXPECT_NO_THROW(c.validate());
  c.endpoint = "inproc://control";  // another process cannot reach it
  EXPECT_THROW(c.validate(), core::ConfigError);
}

}  // namespace
}  // namespace staff::transport
