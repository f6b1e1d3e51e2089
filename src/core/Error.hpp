// Errors: the single assertion point for broken invariants, and configuration errors that say how
// to fix them.
#pragma once

#include <stdexcept>
#include <string>

namespace staff::core {

// Reports a broken internal invariant and aborts. Bad input data never comes here: it is a returned
// value with a reason (see telemetry::RejectReason).
[[noreturn]] void assertionFailed(const char* expression, const char* file, int line,
                                  const char* message);

// A configuration value that cannot be used. `field` names the setting (for example
// "calibration.hbr.nkern"), `problem` what is wrong with the value and `fix` what to write instead.
class ConfigError : public std::runtime_error {
 public:
  ConfigError(std::string field, std::string problem, std::string fix);
  const std::string& field() const { return field_; }
  const std::string& problem() const { return problem_; }
  const std::string& fix() const { return fix_; }

 private:
  std::string field_;    // dotted name of the offending setting
  std::string problem_;  // what is wrong
  std::string fix_;      // how to make it right
};

}  // namespace staff::core

#define STAFF_ASSERT(cond, msg)                                                  \
  do {                                                                           \
    if (!(cond)) ::staff::core::assertionFailed(#cond, __FILE__, __LINE__, msg); \
  } while (false)
