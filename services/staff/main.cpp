// staff: command-line tool with git-style subcommands.
#include <cstdio>
#include <cstring>
#include <exception>
#include <string>

#include "common/Args.hpp"
#include "core/Error.hpp"
#include "staff/Commands.hpp"

namespace {

struct Command {
  const char* name;
  int (*run)(int, char**);
  const char* summary;
};

constexpr Command kCommands[] = {
    {"decode", staff::cli::decodeCommand, "decode a raw packet file to CSV (one row per vector sample)"},
    {"calibrate", staff::cli::calibrateCommand, "calibrate a raw packet file (or volts CSV) to CSV waveforms"},
    {"frames", staff::cli::framesCommand, "frame matrices: GEI J2000 -> GSE, SR2 axes in GSE"},
    {"tf-model", staff::cli::tfModelCommand, "write the analytic-model transfer-function tables"},
    {"replay", staff::cli::replayCommand, "push a raw packet file to a daemon at its recorded pace"},
    {"record", staff::cli::recordCommand, "record raw packets from ZeroMQ to (rotating) files"},
    {"tap", staff::cli::tapCommand, "print a daemon's published messages, report sequence gaps"},
    {"monitors", staff::cli::monitorsCommand,
     "science monitors (STAFF-FGM cross-calibration, polarisation) on a raw packet file"},
    {"sim", staff::cli::simCommand, "simulate a scenario's packet stream (file or live) and its truth"},
    {"keygen", staff::cli::keygenCommand, "write a ZeroMQ CURVE key pair (NAME.secret 0600, NAME.pub)"},
};

void usage(std::FILE* out) {
  std::fprintf(out, "usage: staff <command> [options]\n\ncommands:\n");
  for (const auto& c : kCommands) std::fprintf(out, "  %-10s %s\n", c.name, c.summary);
  std::fprintf(out, "\n`staff <command> --help` describes a command.\n");
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2 || std::strcmp(argv[1], "--help") == 0 || std::strcmp(argv[1], "-h") == 0) {
    usage(argc < 2 ? stderr : stdout);
    return argc < 2 ? 2 : 0;
  }
  for (const auto& c : kCommands) {
    if (std::strcmp(argv[1], c.name) == 0) {
      try {
        return c.run(argc, argv);
      } catch (const staff::cli::UsageError& e) {
        std::fprintf(stderr, "staff %s: %s (see staff %s --help)\n", c.name, e.what(), c.name);
        return 2;
      } catch (const staff::core::ConfigError& e) {
        std::fprintf(stderr, "staff %s: configuration error: %s\n", c.name, e.what());
        return 2;
      } catch (const std::exception& e) {
        std::fprintf(stderr, "staff %s: %s\n", c.name, e.what());
        return 1;
      }
    }
  }
  std::fprintf(stderr, "staff: unknown command '%s'\n", argv[1]);
  usage(stderr);
  return 2;
}
