#include "common/BuildVersion.hpp"

#include "staff/BuildInfo.hpp"

namespace staff::cli {

std::string versionLine(const std::string& program) {
  return program + " " STAFF_BUILD_VERSION " (git " STAFF_BUILD_COMMIT ")";
}

std::string versionWithCommit() {
  return STAFF_BUILD_VERSION "+" STAFF_BUILD_COMMIT;
}

}  // namespace staff::cli
