// staff: command-line tool with git-style subcommands. The batch commands run here; those that
// need ZeroMQ (replay, record, tap, control, keygen, sim --to) run in staff-net, installed beside
// it, so that this executable links no network library (tests/architecture checks it).
#include "common/ExecSibling.hpp"
#include "staff/Commands.hpp"
#include "staff/Dispatch.hpp"

namespace {

using staff::cli::Command;

int inStaffNet(int, char** argv) {
  return staff::cli::execSibling("staff-net", argv);
}
int simFileOrLive(int argc, char** argv) {
  return staff::cli::simCommand(argc, argv, nullptr);
}

constexpr Command kCommands[] = {
    {"decode", staff::cli::decodeCommand,
     "decode a raw packet file to CSV (one row per vector sample)"},
    {"calibrate", staff::cli::calibrateCommand,
     "calibrate a raw packet file (or volts CSV) to CSV waveforms"},
    {"frames", staff::cli::framesCommand, "frame matrices: GEI J2000 -> GSE, SR2 axes in GSE"},
    {"tf-model", staff::cli::tfModelCommand, "write the analytic-model transfer-function tables"},
    {"tf-response", staff::cli::tfResponseCommand,
     "a calibration's kernel response against 1/alpha, leakage, noise gain"},
    {"replay", inStaffNet, "push a raw packet file to a daemon at its recorded pace"},
    {"record", inStaffNet, "record raw packets from ZeroMQ to (rotating) files"},
    {"tap", inStaffNet, "print a daemon's published messages, report sequence gaps"},
    {"monitors", staff::cli::monitorsCommand,
     "science monitors (STAFF-FGM cross-calibration, polarisation) on a raw packet file"},
    {"sim", simFileOrLive, "simulate a scenario's packet stream (file or live) and its truth"},
    {"control", inStaffNet,
     "pause, resume, seek, pace a running staffd's replay; where it is (status)"},
    {"keygen", inStaffNet, "write a ZeroMQ CURVE key pair (NAME.secret 0600, NAME.pub)"},
};

}  // namespace

int main(int argc, char** argv) {
  return staff::cli::dispatch(kCommands, argc, argv);
}
