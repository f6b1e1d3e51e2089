// Errors: assertion point and configuration errors.
#include "core/Error.hpp"

#include <cstdio>
#include <cstdlib>

namespace staff::core {

void assertionFailed(const char* expression, const char* file, int line, const char* message) {
  std::fprintf(stderr, "staff: internal invariant broken: %s (%s) at %s:%d\n", message, expression,
               file, line);
  std::fflush(stderr);
  std::abort();
}

ConfigError::ConfigError(std::string field, std::string problem, std::string fix)
    : std::runtime_error(field + ": " + problem + " (fix: " + fix + ")"),
      field_(std::move(field)),
      problem_(std::move(problem)),
      fix_(std::move(fix)) {}

}  // namespace staff::core
