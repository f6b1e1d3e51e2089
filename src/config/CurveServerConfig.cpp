// CURVE key files: Z85 text (ZeroMQ RFC 32), permission checks, allow-lists.
#include "config/CurveServerConfig.hpp"

#include <sys/stat.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <stdexcept>

#include "core/Error.hpp"

namespace staff::transport {
namespace {

// Z85 (ZeroMQ RFC 32): every 4 octets, big-endian, as 5 base-85 digits from this alphabet.
constexpr char kZ85[] =
    "0123456789abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ.-:+=^!/*?&<>()[]{}@%$#";

int z85Digit(char c) {
  for (int i = 0; i < 85; ++i)
    if (kZ85[i] == c) return i;
  return -1;
}

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r\n");
  if (b == std::string::npos) return {};
  return s.substr(b, s.find_last_not_of(" \t\r\n") - b + 1);
}

// Appends the keys of one file; `single`: only the first key line counts.
void readKeys(const std::string& path, bool single, std::vector<CurveKey>& out) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot read");
  std::string line;
  int n = 0;
  while (std::getline(in, line)) {
    ++n;
    const std::string t = trim(line);
    if (t.empty() || t[0] == '#') continue;
    CurveKey k;
    if (!parseZ85Key(t, k))
      throw std::runtime_error(path + ":" + std::to_string(n) +
                               ": not a CURVE key (40 Z85 characters, as written by " +
                               "`staff keygen`)");
    out.push_back(k);
    if (single) return;
  }
  if (single)
    throw std::runtime_error(path +
                             ": no key in the file (write the 40-character Z85 key on one line)");
}

}  // namespace

bool parseZ85Key(const std::string& text, CurveKey& key) {
  if (text.size() != 40) return false;
  CurveKey out{};
  for (std::size_t group = 0; group < 8; ++group) {
    std::uint64_t value = 0;
    for (std::size_t i = 0; i < 5; ++i) {
      const int d = z85Digit(text[5 * group + i]);
      if (d < 0) return false;
      value = value * 85 + static_cast<std::uint64_t>(d);
    }
    if (value > 0xFFFFFFFFull) return false;  // "#####" and the like: more than 32 bits
    for (std::size_t b = 0; b < 4; ++b)
      out[4 * group + b] = static_cast<std::uint8_t>(value >> (24 - 8 * b));
  }
  key = out;
  return true;
}

std::string z85(const CurveKey& key) {
  std::string text(40, ' ');
  for (std::size_t group = 0; group < 8; ++group) {
    std::uint32_t value = 0;
    for (std::size_t b = 0; b < 4; ++b) value = (value << 8) | key[4 * group + b];
    for (std::size_t i = 5; i-- > 0;) {
      text[5 * group + i] = kZ85[value % 85];
      value /= 85;
    }
  }
  return text;
}

CurveKey readKeyFile(const std::string& path) {
  std::vector<CurveKey> keys;
  readKeys(path, true, keys);
  return keys.front();
}

std::vector<CurveKey> readAllowList(const std::string& path) {
  namespace fs = std::filesystem;
  std::vector<CurveKey> keys;
  std::error_code ec;
  if (fs::is_directory(path, ec)) {
    std::vector<fs::path> files;
    for (const auto& e : fs::directory_iterator(path))
      if (e.is_regular_file() && e.path().filename().string()[0] != '.') files.push_back(e.path());
    std::sort(files.begin(), files.end());
    for (const auto& f : files) readKeys(f.string(), false, keys);
  } else {
    readKeys(path, false, keys);
  }
  std::sort(keys.begin(), keys.end());
  keys.erase(std::unique(keys.begin(), keys.end()), keys.end());
  return keys;
}

void checkSecretKeyPermissions(const std::string& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0)
    throw std::runtime_error(path + ": cannot stat the secret key file");
  if (!S_ISREG(st.st_mode))
    throw std::runtime_error(path + ": the secret key is not a regular file");
  if ((st.st_mode & 077) != 0) {
    char mode[8];
    std::snprintf(mode, sizeof mode, "%04o", static_cast<unsigned>(st.st_mode & 07777));
    throw std::runtime_error(path + ": the secret key file has mode " + mode +
                             ": group or others may access it, so staffd refuses to use it");
  }
}

void CurveServerConfig::load(const std::string& field) {
  if (secretKeyFile.empty())
    throw core::ConfigError(
        field + ".secret_key_file", "is missing",
        "give the server's Z85 secret key file (staff keygen --out NAME writes NAME.secret)");
  if (allowedClients.empty())
    throw core::ConfigError(field + ".allowed_clients",
                            "is missing: CURVE without an allow-list admits anyone",
                            "give a file or directory of the clients' Z85 public keys (NAME.pub)");
  try {
    checkSecretKeyPermissions(secretKeyFile);
  } catch (const std::exception& e) {
    throw core::ConfigError(field + ".secret_key_file", e.what(),
                            "chmod 600 " + secretKeyFile + " (owned by the user staffd runs as)");
  }
  try {
    secretKey = readKeyFile(secretKeyFile);
  } catch (const std::exception& e) {
    throw core::ConfigError(field + ".secret_key_file", e.what(),
                            "write the key with `staff keygen`");
  }
  try {
    allowed = readAllowList(allowedClients);
  } catch (const std::exception& e) {
    throw core::ConfigError(field + ".allowed_clients", e.what(),
                            "one Z85 public key a line, '#' for comments");
  }
  if (allowed.empty())
    throw core::ConfigError(
        field + ".allowed_clients",
        "'" + allowedClients + "' holds no client key: no client could connect",
        "put the clients' public keys there (NAME.pub of `staff keygen --out NAME`, one per file "
        "in a directory, or one a line in a file)");
  enabled = true;
}

}  // namespace staff::transport
