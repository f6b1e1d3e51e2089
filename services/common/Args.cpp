// Command-line parsing.
#include "common/Args.hpp"

#include <cstdlib>

namespace staff::cli {

Args::Args(int argc, char** argv, int first, std::set<std::string> flags,
           std::set<std::string> options) {
  for (int i = first; i < argc; ++i) {
    std::string a = argv[i];
    if (a.rfind("--", 0) == 0 && a.size() > 2) {
      std::string name = a.substr(2);
      std::optional<std::string> inlineValue;
      if (auto eq = name.find('='); eq != std::string::npos) {
        inlineValue = name.substr(eq + 1);
        name = name.substr(0, eq);
      }
      if (flags.count(name)) {
        if (inlineValue) throw UsageError("--" + name + " takes no value");
        flags_.insert(name);
      } else if (options.count(name)) {
        if (inlineValue) {
          options_.emplace(name, *inlineValue);
        } else {
          if (i + 1 >= argc) throw UsageError("--" + name + " needs a value");
          options_.emplace(name, argv[++i]);
        }
      } else {
        throw UsageError("unknown option --" + name);
      }
    } else {
      positionals_.push_back(a);
    }
  }
}

std::optional<std::string> Args::option(const std::string& name) const {
  auto range = options_.equal_range(name);
  if (range.first == range.second) return std::nullopt;
  return std::prev(range.second)->second;  // the last one given wins
}

std::vector<std::string> Args::all(const std::string& name) const {
  std::vector<std::string> out;
  auto range = options_.equal_range(name);
  for (auto it = range.first; it != range.second; ++it) out.push_back(it->second);
  return out;
}

std::string Args::require(const std::string& name) const {
  auto v = option(name);
  if (!v) throw UsageError("--" + name + " is required");
  return *v;
}

double Args::number(const std::string& name, double fallback) const {
  auto v = option(name);
  if (!v) return fallback;
  char* end = nullptr;
  const double d = std::strtod(v->c_str(), &end);
  if (end == v->c_str() || *end != '\0')
    throw UsageError("--" + name + " needs a number, got '" + *v + "'");
  return d;
}

}  // namespace staff::cli
