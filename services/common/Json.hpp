// A tiny JSON object writer for one-line summaries on stderr (no parsing).
#pragma once

#include <cstdint>
#include <string>
#include <string_view>

namespace staff::cli {

class JsonObject {
 public:
  JsonObject& add(std::string_view key, std::int64_t v);
  JsonObject& add(std::string_view key, std::uint64_t v);
  JsonObject& add(std::string_view key, int v) { return add(key, static_cast<std::int64_t>(v)); }
  JsonObject& add(std::string_view key, double v);
  JsonObject& add(std::string_view key, bool v);
  JsonObject& add(std::string_view key, std::string_view v);
  JsonObject& add(std::string_view key, const char* v) { return add(key, std::string_view(v)); }
  JsonObject& add(std::string_view key, const JsonObject& nested);
  std::string str() const { return "{" + body_ + "}"; }

 private:
  void key(std::string_view k);
  std::string body_;  // comma-separated members so far
};

std::string jsonEscape(std::string_view s);

}  // namespace staff::cli
