// Minimal command-line parsing for the staff tools: positionals, --flag and --option VALUE.
#pragma once

#include <map>
#include <optional>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

namespace staff::cli {

// Thrown for a bad command line; the message says what to type instead.
struct UsageError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

class Args {
 public:
  // `flags` take no value, `options` take one (repeatable options keep every value).
  Args(int argc, char** argv, int first, std::set<std::string> flags,
       std::set<std::string> options);

  const std::vector<std::string>& positionals() const { return positionals_; }
  bool flag(const std::string& name) const { return flags_.count(name) != 0; }
  std::optional<std::string> option(const std::string& name) const;
  std::vector<std::string> all(const std::string& name) const;
  std::string require(const std::string& name) const;
  double number(const std::string& name, double fallback) const;

 private:
  std::vector<std::string> positionals_;
  std::set<std::string> flags_;
  std::multimap<std::string, std::string> options_;
};

}  // namespace staff::cli
