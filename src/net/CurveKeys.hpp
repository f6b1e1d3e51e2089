// What of ZeroMQ CURVE needs libzmq: deriving a public key, making a socket a CURVE client,
// generating a key pair (the key files themselves: config/CurveServerConfig.hpp).
#pragma once

#include <string>

#include "config/CurveServerConfig.hpp"

namespace staff::transport {

// The public key of a secret key (zmq_curve_public); throws core::ConfigError naming `field`
// (e.g. "output.curve") when libzmq has no CURVE.
CurveKey curvePublicKey(const CurveKey& secretKey, const std::string& field);

// Makes `socket` (before connect) a CURVE client of the server whose public key is in
// `serverKeyFile`, with the key pair NAME.secret / NAME.pub of `keyName` (as `staff keygen --out
// NAME` writes them; the secret file gets the same permission check as the server's). Throws
// std::runtime_error naming the file.
void applyCurveClient(void* socket, const std::string& serverKeyFile, const std::string& keyName);

// A fresh key pair (zmq_curve_keypair), Z85 text.
struct CurveKeyPairText {
  std::string publicKey;
  std::string secretKey;
};
CurveKeyPairText generateCurveKeyPair();

}  // namespace staff::transport
