// CURVE key files: Z85 text, permission checks, allow-lists.
#include "transport/CurveKeys.hpp"

#include <sys/stat.h>
#include <zmq.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <stdexcept>

#include "core/Error.hpp"

namespace staff::transport {
namespace {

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
      throw std::runtime_error(path + ":" + std::to_string(n) + ": not a CURVE key (40 Z85 characters, as written by " +
                               "`staff keygen`)");
    out.push_back(k);
    if (single) return;
  }
  if (single) throw std::runtime_error(path + ": no key in the file (write the 40-character Z85 key on one line)");
}

}  // namespace

bool parseZ85Key(const std::string& text, CurveKey& key) {
  if (text.size() != 40) return false;
  return zmq_z85_decode(key.data(), text.c_str()) != nullptr;
}

std::string z85(const CurveKey& key) {
  char buf[41];
  if (!zmq_z85_encode(buf, key.data(), key.size())) return {};
  return std::string(buf, 40);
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
  if (::stat(path.c_str(), &st) != 0) throw std::runtime_error(path + ": cannot stat the secret key file");
  if (!S_ISREG(st.st_mode)) throw std::runtime_error(path + ": the secret key is not a regular file");
  if ((st.st_mode & 077) != 0) {
    char mode[8];
    std::snprintf(mode, sizeof mode, "%04o", static_cast<unsigned>(st.st_mode & 07777));
    throw std::runtime_error(path + ": the secret key file has mode " + mode +
                             ": group or others may access it, so staffd refuses to use it");
  }
}

void CurveServerConfig::load(const std::string& field) {
  if (secretKeyFile.empty())
    throw core::ConfigError(field + ".secret_key_file", "is missing",
                            "give the server's Z85 secret key file (staff keygen --out NAME writes NAME.secret)");
  if (allowedClients.empty())
    throw core::ConfigError(field + ".allowed_clients", "is missing: CURVE without an allow-list admits anyone",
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
    throw core::ConfigError(field + ".secret_key_file", e.what(), "write the key with `staff keygen`");
  }
  char pub[41];
  const std::string secretText = z85(secretKey);
  if (zmq_curve_public(pub, secretText.c_str()) != 0 || !parseZ85Key(std::string(pub, 40), publicKey))
    throw core::ConfigError(field + ".secret_key_file", "cannot derive the public key (libzmq without CURVE?)",
                            "install a libzmq built with CURVE (Debian 12's libzmq5 has it)");
  try {
    allowed = readAllowList(allowedClients);
  } catch (const std::exception& e) {
    throw core::ConfigError(field + ".allowed_clients", e.what(), "one Z85 public key a line, '#' for comments");
  }
  if (allowed.empty())
    throw core::ConfigError(
        field + ".allowed_clients",
        "'" + allowedClients + "' holds no client key: no client could connect",
        "put the clients' public keys there (NAME.pub of `staff keygen --out NAME`, one per file "
        "in a directory, or one a line in a file)");
  enabled = true;
}

void applyCurveClient(void* socket, const std::string& serverKeyFile, const std::string& keyName) {
  const CurveKey server = readKeyFile(serverKeyFile);
  checkSecretKeyPermissions(keyName + ".secret");
  const CurveKey secret = readKeyFile(keyName + ".secret");
  const CurveKey pub = readKeyFile(keyName + ".pub");
  if (zmq_setsockopt(socket, ZMQ_CURVE_SERVERKEY, server.data(), server.size()) != 0 ||
      zmq_setsockopt(socket, ZMQ_CURVE_PUBLICKEY, pub.data(), pub.size()) != 0 ||
      zmq_setsockopt(socket, ZMQ_CURVE_SECRETKEY, secret.data(), secret.size()) != 0)
    throw std::runtime_error(std::string("cannot set the CURVE client keys: ") + zmq_strerror(zmq_errno()));
}

CurveKeyPairText generateCurveKeyPair() {
  char pub[41], sec[41];
  if (zmq_curve_keypair(pub, sec) != 0)
    throw std::runtime_error(std::string("zmq_curve_keypair: ") + zmq_strerror(zmq_errno()));
  return {std::string(pub, 40), std::string(sec, 40)};
}

}  // namespace staff::transport
