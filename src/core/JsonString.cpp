#include "core/JsonString.hpp"

#include <cstdio>

namespace staff::core {

std::string jsonQuoted(std::string_view s) {
  std::string out = "\"";
  for (const char c : s) {
    switch (c) {
      case '"':
        out += "\\\"";
        break;
      case '\\':
        out += "\\\\";
        break;
      case '\n':
        out += "\\n";
        break;
      case '\t':
        out += "\\t";
        break;
      default:
        if (static_cast<unsigned char>(c) < 0x20) {
          char tmp[8];
          std::snprintf(tmp, sizeof tmp, "\\u%04x",
                        static_cast<unsigned>(static_cast<unsigned char>(c)));
          out += tmp;
        } else {
          out += c;
        }
    }
  }
  return out + "\"";
}

}  // namespace staff::core
