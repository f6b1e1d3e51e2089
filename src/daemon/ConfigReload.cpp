// What a SIGHUP reload can apply live (ConfigReload.hpp).
#include "daemon/ConfigReload.hpp"

namespace staff::transport {
namespace {

// The sections a reload applies: the calibration tables and settings.
bool appliesLive(const std::string& section) {
  return section == "transfer_functions" || section == "calibration";
}

// `config` with only `field` kept, serialised (equal strings: equal sections).
std::string onlyField(const v1::StaffdConfig& config, const google::protobuf::FieldDescriptor* f) {
  v1::StaffdConfig x = config;
  const auto* d = x.GetDescriptor();
  const auto* r = x.GetReflection();
  for (int i = 0; i < d->field_count(); ++i)
    if (d->field(i) != f) r->ClearField(&x, d->field(i));
  return x.SerializeAsString();
}

}  // namespace

std::vector<std::string> settingsNotLive(const DaemonConfig& running, const DaemonConfig& next) {
  std::vector<std::string> differ;
  const auto* d = v1::StaffdConfig::descriptor();
  for (int i = 0; i < d->field_count(); ++i) {
    const auto* f = d->field(i);
    if (appliesLive(f->name())) continue;
    if (onlyField(running.effective, f) != onlyField(next.effective, f))
      differ.push_back(f->name());
  }
  if (running.effective.calibration().gse_high_pass_hz() !=
      next.effective.calibration().gse_high_pass_hz())
    differ.push_back("calibration.gse_high_pass_hz");
  return differ;
}

}  // namespace staff::transport
