// A JSON string literal (quotes included) for any bytes: ", \ and control characters escaped.
// Shared by the command-line summaries and the daemon's JSON log lines.
#pragma once

#include <string>
#include <string_view>

namespace staff::core {

std::string jsonQuoted(std::string_view s);

}  // namespace staff::core
