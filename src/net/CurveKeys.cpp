// CURVE with libzmq: public key derivation, client sockets, key pairs.
#include "net/CurveKeys.hpp"

#include <zmq.h>

#include <stdexcept>

#include "core/Error.hpp"

namespace staff::transport {

CurveKey curvePublicKey(const CurveKey& secretKey, const std::string& field) {
  char pub[41];
  CurveKey publicKey{};
  if (zmq_curve_public(pub, z85(secretKey).c_str()) != 0 ||
      !parseZ85Key(std::string(pub, 40), publicKey))
    throw core::ConfigError(field + ".secret_key_file",
                            "cannot derive the public key (libzmq without CURVE?)",
                            "install a libzmq built with CURVE (Debian 12's libzmq5 has it)");
  return publicKey;
}

void applyCurveClient(void* socket, const std::string& serverKeyFile, const std::string& keyName) {
  const CurveKey server = readKeyFile(serverKeyFile);
  checkSecretKeyPermissions(keyName + ".secret");
  const CurveKey secret = readKeyFile(keyName + ".secret");
  const CurveKey pub = readKeyFile(keyName + ".pub");
  if (zmq_setsockopt(socket, ZMQ_CURVE_SERVERKEY, server.data(), server.size()) != 0 ||
      zmq_setsockopt(socket, ZMQ_CURVE_PUBLICKEY, pub.data(), pub.size()) != 0 ||
      zmq_setsockopt(socket, ZMQ_CURVE_SECRETKEY, secret.data(), secret.size()) != 0)
    throw std::runtime_error(std::string("cannot set the CURVE client keys: ") +
                             zmq_strerror(zmq_errno()));
}

CurveKeyPairText generateCurveKeyPair() {
  char pub[41], sec[41];
  if (zmq_curve_keypair(pub, sec) != 0)
    throw std::runtime_error(std::string("zmq_curve_keypair: ") + zmq_strerror(zmq_errno()));
  return {std::string(pub, 40), std::string(sec, 40)};
}

}  // namespace staff::transport
