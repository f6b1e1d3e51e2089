// ZeroMQ CURVE key material for staffd's server sockets (docs/security.md): the server secret key
// and the allow-list of client public keys, read from Z85 text files with permission checks. No
// libzmq here (Z85 is ZeroMQ RFC 32, written out): what needs the library is net/CurveKeys.hpp.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace staff::transport {

using CurveKey = std::array<std::uint8_t, 32>;  // a binary CURVE key (Z85 text: 40 characters)

// CURVE on one bound socket: the daemon is the CURVE server; clients must present a public key
// from the allow-list (checked by the ZAP handler in the socket's context). Loaded once at start.
struct CurveServerConfig {
  bool enabled = false;
  std::string secretKeyFile;      // Z85 secret key; must not be group/world accessible
  std::string allowedClients;     // a file of Z85 public keys (one a line) or a directory of them
  CurveKey secretKey{};           // decoded from secretKeyFile (public key: curvePublicKey, net/)
  std::vector<CurveKey> allowed;  // decoded from allowedClients, sorted, unique

  // Reads both files; throws core::ConfigError naming `field` (e.g. "inputs[0].curve") and the fix.
  void load(const std::string& field);
};

// Z85 text <-> binary key; parseZ85Key returns false when `text` is not 40 valid Z85 characters.
bool parseZ85Key(const std::string& text, CurveKey& key);
std::string z85(const CurveKey& key);

// The key of a key file: the first line that is neither empty nor a '#' comment, trimmed.
// Throws std::runtime_error "FILE:LINE: ..." when there is none or it is not a key.
CurveKey readKeyFile(const std::string& path);
// Every key of an allow-list file (one a line, '#' comments) or of every regular file in a
// directory (sorted by name). Throws std::runtime_error "FILE:LINE: ..." on a line that is not a
// key.
std::vector<CurveKey> readAllowList(const std::string& path);
// Throws std::runtime_error when `path` is not a regular file or group/others have any access to it
// (mode & 077): a readable secret key lets anyone impersonate the server.
void checkSecretKeyPermissions(const std::string& path);

}  // namespace staff::transport
