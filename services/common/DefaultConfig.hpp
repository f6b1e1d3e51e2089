// The configuration file of staffd and `staff calibrate` when no --config is given: an installed
// executable reads /etc/staff/staffd.textproto (STAFF_INSTALL_CONFDIR at build time); one run from
// the build directory it was built in reads the source tree's config/staffd.textproto, wherever
// it is started from. Never a path relative to the current directory (docs/operations.md).
#pragma once

#include <string>

namespace staff::cli {

// The default configuration path; throws UsageError naming the path looked for and the fix when
// that file does not exist.
std::string defaultConfigPath();

}  // namespace staff::cli
