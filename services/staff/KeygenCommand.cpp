// staff keygen --out NAME: a ZeroMQ CURVE key pair for staffd or its clients (docs/security.md).
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <stdexcept>
#include <string>

#include "common/Args.hpp"
#include "net/CurveKeys.hpp"
#include "staff/Commands.hpp"

namespace staff::cli {
namespace {

constexpr const char* kHelp = R"(usage: staff keygen --out NAME [--force]

Writes a new ZeroMQ CURVE key pair (zmq_curve_keypair, Z85 text, docs/security.md):
  NAME.secret  the secret key, mode 0600 (created so; never group/world readable)
  NAME.pub     the public key, mode 0644: give it to the peers (the server key a client needs,
               or the client key to add to staffd's allowed_clients)
Refuses to overwrite existing files unless --force. Prints the public key on stdout.
)";

void writeKeyFile(const std::string& path, const std::string& text, mode_t mode, bool force) {
  const int flags = O_WRONLY | O_CREAT | O_CLOEXEC | (force ? O_TRUNC : O_EXCL);
  const int fd = ::open(path.c_str(), flags, mode);
  if (fd < 0)
    throw std::runtime_error("cannot create " + path + ": " + std::strerror(errno) +
                             (errno == EEXIST ? " (use --force to replace it)" : ""));
  // An existing file keeps its old mode under O_TRUNC: set it explicitly.
  const bool ok = ::fchmod(fd, mode) == 0 &&
                  ::write(fd, text.data(), text.size()) == static_cast<ssize_t>(text.size()) &&
                  ::fsync(fd) == 0;
  const int err = errno;
  ::close(fd);
  if (!ok) throw std::runtime_error("cannot write " + path + ": " + std::strerror(err));
}

}  // namespace

int keygenCommand(int argc, char** argv) {
  Args args(argc, argv, 2, {"help", "force"}, {"out"});
  if (args.flag("help")) {
    std::fputs(kHelp, stdout);
    return 0;
  }
  if (!args.positionals().empty())
    throw UsageError("unexpected argument '" + args.positionals()[0] + "'");
  const std::string name = args.require("out");
  const auto pair = transport::generateCurveKeyPair();
  writeKeyFile(name + ".secret",
               "# staff CURVE secret key: keep private (mode 0600)\n" + pair.secretKey + "\n", 0600,
               args.flag("force"));
  writeKeyFile(name + ".pub", "# staff CURVE public key\n" + pair.publicKey + "\n", 0644,
               args.flag("force"));
  std::printf("%s\n", pair.publicKey.c_str());
  return 0;
}

}  // namespace staff::cli
