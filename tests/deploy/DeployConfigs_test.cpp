// The daemon configurations shipped under deploy/ load with staffd's own loader (file:line errors,
// validation, transfer-function directory), in the directory layout they are installed in: the
// container's /etc/staff/staffd.textproto beside transfer-functions/, the Kubernetes ConfigMaps in
// /etc/staff/conf.d/ with "../transfer-functions". A temporary directory rebuilds each layout with
// a link to config/transfer-functions.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "config/DaemonConfig.hpp"

namespace staff::transport {
namespace {

namespace fs = std::filesystem;
const fs::path kSource = STAFF_SOURCE_DIR;

// A fresh directory with transfer-functions -> config/transfer-functions; removed at the end.
class Layout {
 public:
  explicit Layout(const std::string& name)
      : root_(fs::path(testing::TempDir()) / ("deploy_configs_" + name)) {
    fs::remove_all(root_);
    fs::create_directories(root_ / "conf.d");
    fs::create_directory_symlink(kSource / "config" / "transfer-functions",
                                 root_ / "transfer-functions");
  }
  ~Layout() { fs::remove_all(root_); }
  // Copies `file` to root/sub/staffd.textproto and returns that path.
  std::string install(const fs::path& file, const std::string& sub) const {
    const fs::path to = sub.empty() ? root_ / "staffd.textproto" : root_ / sub / "staffd.textproto";
    fs::copy_file(file, to, fs::copy_options::overwrite_existing);
    return to.string();
  }

 private:
  fs::path root_;  // the temporary /etc/staff
};

TEST(DeployConfigs, ContainerConfigurationLoadsAndListensOnAllInterfaces) {
  Layout etc("container");
  const auto cfg = loadDaemonConfig(etc.install(kSource / "deploy/container/staffd.textproto", ""));
  EXPECT_EQ(cfg.spacecraftIds(), (std::vector<int>{1, 2, 3, 4}));
  ASSERT_EQ(cfg.inputs.size(), 1u);
  EXPECT_EQ(cfg.inputs[0].endpoint, "tcp://0.0.0.0:5555");
  EXPECT_EQ(cfg.publisher.endpoint, "tcp://0.0.0.0:5556");
  EXPECT_EQ(cfg.metrics.address, "0.0.0.0:9464");
  EXPECT_EQ(cfg.metrics.http, HttpEndpoint::kServe);
}

TEST(DeployConfigs, ContainerConfigurationDiffersFromTheDefaultOnlyInAddresses) {
  Layout etc("container_vs_default");
  auto shipped = loadDaemonConfig(etc.install(kSource / "deploy/container/staffd.textproto", ""));
  Layout def("default");
  auto reference = loadDaemonConfig(def.install(kSource / "config/staffd.textproto", ""));
  for (auto* c : {&shipped, &reference}) {
    c->effective.mutable_inputs(0)->clear_endpoint();
    c->effective.mutable_output()->clear_endpoint();
    c->effective.mutable_metrics()->clear_address();
    c->effective.mutable_transfer_functions()->clear_directory();
  }
  EXPECT_EQ(shipped.effective.SerializeAsString(), reference.effective.SerializeAsString())
      << effectiveConfigText(shipped) << "\nvs\n"
      << effectiveConfigText(reference);
}

TEST(DeployConfigs, EachKubernetesStreamEnablesItsOneSpacecraft) {
  for (int sc = 1; sc <= 4; ++sc) {
    SCOPED_TRACE("staffd-sc" + std::to_string(sc));
    Layout etc("k8s_sc" + std::to_string(sc));
    const auto file =
        kSource / ("deploy/kubernetes/config/staffd-sc" + std::to_string(sc) + ".textproto");
    const auto cfg = loadDaemonConfig(etc.install(file, "conf.d"));
    EXPECT_EQ(cfg.spacecraftIds(), (std::vector<int>{sc}));
    ASSERT_EQ(cfg.inputs.size(), 1u);
    EXPECT_EQ(cfg.inputs[0].endpoint, "tcp://0.0.0.0:5555");
    EXPECT_EQ(cfg.publisher.endpoint, "tcp://0.0.0.0:5556");
    EXPECT_EQ(cfg.metrics.address, "0.0.0.0:9464");
    EXPECT_EQ(cfg.preset, "caa");
  }
}

TEST(DeployConfigs, ReprocessingConfigurationLoadsWithTheCaaKernels) {
  Layout etc("k8s_reprocess");
  const auto cfg = loadDaemonConfig(
      etc.install(kSource / "deploy/kubernetes/config/staff-reprocess.textproto", "conf.d"));
  EXPECT_EQ(cfg.spacecraftIds(), (std::vector<int>{1, 2, 3, 4}));
  // reprocess-day.sh's OVERLAP_BYTES (256 KiB) is computed for these kernels: Nkern/2 + Nshift/2
  // plus a 4096-sample packet at 27 octets per sample must fit at both rates.
  const double nbrOctets = (cfg.nbr.nkern / 2 + cfg.nbr.nshift / 2 + 4096) * 27.0;
  const double hbrOctets = (cfg.hbr.nkern / 2 + cfg.hbr.nshift / 2 + 4096) * 27.0;
  EXPECT_LE(nbrOctets, 262144.0);
  EXPECT_LE(hbrOctets, 262144.0);
}

TEST(DeployConfigs, AWrongFieldIsRejectedWithItsLine) {
  // The loader this test relies on does fail on a bad file (so the passes above mean something).
  Layout etc("bad");
  const auto path =
      etc.install(kSource / "deploy/kubernetes/config/staffd-sc1.textproto", "conf.d");
  { std::ofstream(path, std::ios::app) << "\nspacecraft { idd: 2 }\n"; }
  EXPECT_THROW(loadDaemonConfig(path), ConfigFileError);
}

}  // namespace
}  // namespace staff::transport
