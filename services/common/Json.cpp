// JSON summary writer.
#include "common/Json.hpp"

#include <charconv>
#include <cmath>
#include <cstdio>

#include "core/JsonString.hpp"

namespace staff::cli {

std::string jsonEscape(std::string_view s) {
  return core::jsonQuoted(s);
}

void JsonObject::key(std::string_view k) {
  if (!body_.empty()) body_ += ',';
  body_ += jsonEscape(k);
  body_ += ':';
}

JsonObject& JsonObject::add(std::string_view k, std::int64_t v) {
  key(k);
  body_ += std::to_string(v);
  return *this;
}
JsonObject& JsonObject::add(std::string_view k, std::uint64_t v) {
  key(k);
  body_ += std::to_string(v);
  return *this;
}
JsonObject& JsonObject::add(std::string_view k, double v) {
  key(k);
  if (!std::isfinite(v)) {
    body_ += "null";
  } else {
    char tmp[32];
    auto r = std::to_chars(tmp, tmp + sizeof tmp, v);
    body_.append(tmp, r.ptr);
  }
  return *this;
}
JsonObject& JsonObject::add(std::string_view k, bool v) {
  key(k);
  body_ += v ? "true" : "false";
  return *this;
}
JsonObject& JsonObject::add(std::string_view k, std::string_view v) {
  key(k);
  body_ += jsonEscape(v);
  return *this;
}
JsonObject& JsonObject::add(std::string_view k, const JsonObject& nested) {
  key(k);
  body_ += nested.str();
  return *this;
}

}  // namespace staff::cli
