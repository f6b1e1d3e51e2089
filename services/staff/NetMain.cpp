// staff-net: the `staff` commands that need ZeroMQ, run by `staff` (git style: `staff tap ...`
// execs `staff-net tap ...`); the same arguments, help and exit statuses.
#include "staff/Commands.hpp"
#include "staff/Dispatch.hpp"

namespace {

using staff::cli::Command;

constexpr Command kCommands[] = {
    {"replay", staff::cli::replayCommand,
     "push a raw packet file to a daemon at its recorded pace"},
    {"record", staff::cli::recordCommand, "record raw packets from ZeroMQ to (rotating) files"},
    {"tap", staff::cli::tapCommand, "print a daemon's published messages, report sequence gaps"},
    {"sim", staff::cli::simLiveCommand, "simulate a scenario's packet stream live to a daemon"},
    {"control", staff::cli::controlCommand,
     "pause, resume, seek, pace a running staffd's replay; where it is (status)"},
    {"keygen", staff::cli::keygenCommand,
     "write a ZeroMQ CURVE key pair (NAME.secret 0600, NAME.pub)"},
};

}  // namespace

int main(int argc, char** argv) {
  return staff::cli::dispatch(kCommands, argc, argv);
}
