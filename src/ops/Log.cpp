#include "ops/Log.hpp"

#include <charconv>
#include <cmath>
#include <ctime>

#include "core/JsonString.hpp"

namespace staff::transport {
namespace {

std::string utcNow() {
  const auto now = std::chrono::system_clock::now();
  const std::time_t t = std::chrono::system_clock::to_time_t(now);
  const auto ms =
      std::chrono::duration_cast<std::chrono::milliseconds>(now.time_since_epoch()).count() % 1000;
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[96];
  std::snprintf(buf, sizeof buf, "%04d-%02d-%02dT%02d:%02d:%02d.%03dZ", tm.tm_year + 1900,
                tm.tm_mon + 1, tm.tm_mday, tm.tm_hour, tm.tm_min, tm.tm_sec, static_cast<int>(ms));
  return buf;
}

void jsonString(std::string& out, const std::string& s) {
  out += core::jsonQuoted(s);
}

// Text values with spaces, quotes or '=' are quoted so that the line stays key=value parseable.
std::string textValue(const std::string& v) {
  if (!v.empty() && v.find_first_of(" \"=\t\n") == std::string::npos) return v;
  std::string q;
  jsonString(q, v);
  return q;
}

}  // namespace

LogValue::LogValue(double v) {
  if (!std::isfinite(v)) {
    text = std::isnan(v) ? "NaN" : (v > 0 ? "+Inf" : "-Inf");  // JSON has no such numbers
    return;
  }
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);  // shortest round-trip form
  text.assign(buf, r.ptr);
  number = true;
}

const char* logLevelName(LogLevel level) {
  switch (level) {
    case LogLevel::kDebug:
      return "debug";
    case LogLevel::kInfo:
      return "info";
    case LogLevel::kWarning:
      return "warning";
    case LogLevel::kError:
      return "error";
  }
  return "info";
}

Logger::Logger(LogLevel minLevel, bool json, std::FILE* out)
    : min_(minLevel), json_(json), out_(out) {}

std::string Logger::format(LogLevel level, const std::string& event, const Fields& fields) const {
  std::string line;
  if (json_) {
    line = "{\"ts\":\"" + utcNow() + "\",\"level\":\"" + logLevelName(level) + "\",\"event\":";
    jsonString(line, event);
    for (const auto& [k, v] : fields) {
      line += ',';
      jsonString(line, k);
      line += ':';
      if (v.number)
        line += v.text;
      else
        jsonString(line, v.text);
    }
    line += '}';
  } else {
    line = utcNow() + " " + logLevelName(level) + " " + event;
    for (const auto& [k, v] : fields) line += " " + k + "=" + textValue(v.text);
  }
  return line;
}

void Logger::log(LogLevel level, const std::string& event, const Fields& fields) {
  if (!enabled(level)) return;
  const std::string line = format(level, event, fields);
  std::lock_guard lock(mu_);
  std::fprintf(out_, "%s\n", line.c_str());
  std::fflush(out_);
}

bool Logger::rateLimit(const std::string& key, std::chrono::steady_clock::duration interval,
                       std::uint64_t& suppressed) {
  const auto now = std::chrono::steady_clock::now();
  std::lock_guard lock(mu_);
  Slot& s = slots_[key];
  if (s.used && now - s.last < interval) {
    ++s.suppressed;
    return false;
  }
  suppressed = s.suppressed;
  s.suppressed = 0;
  s.used = true;
  s.last = now;
  return true;
}

}  // namespace staff::transport
