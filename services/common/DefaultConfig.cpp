#include "common/DefaultConfig.hpp"

#include <filesystem>
#include <system_error>

#include "common/Args.hpp"

namespace staff::cli {
namespace {

// Whether this executable lies under the build directory it was built in (not installed).
bool runFromBuildTree() {
  std::error_code ec;
  const auto self = std::filesystem::canonical("/proc/self/exe", ec);
  if (ec) return false;
  const auto build = std::filesystem::weakly_canonical(STAFF_BUILD_DIR, ec);
  if (ec) return false;
  const auto rel = self.lexically_relative(build);
  return !rel.empty() && *rel.begin() != "..";
}

}  // namespace

std::string defaultConfigPath() {
  const bool fromBuild = runFromBuildTree();
  const std::string path = fromBuild ? STAFF_SOURCE_CONFIG : STAFF_INSTALLED_CONFIG;
  std::error_code ec;
  if (std::filesystem::is_regular_file(path, ec)) return path;
  throw UsageError(
      "no --config given, and the default configuration " + path +
      (fromBuild ? " (the source tree's, for a build run from its build directory)"
                 : " (the installed default)") +
      " does not exist: give --config FILE" +
      (fromBuild ? "" : ", or install one there (cmake --install; docs/operations.md)"));
}

}  // namespace staff::cli
