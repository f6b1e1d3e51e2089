// The command table and argv[1] dispatch shared by `staff` and staff-net.
#include "staff/Dispatch.hpp"

#include <cstdio>
#include <cstring>
#include <exception>
#include <string>

#include "common/Args.hpp"
#include "common/BuildVersion.hpp"
#include "core/Error.hpp"

namespace staff::cli {
namespace {

void usage(std::span<const Command> commands, std::FILE* out) {
  std::fprintf(out, "usage: staff <command> [options]\n\ncommands:\n");
  for (const auto& c : commands) std::fprintf(out, "  %-10s %s\n", c.name, c.summary);
  std::fprintf(out,
               "\n`staff help <command>` (or `staff <command> --help`) describes a command;\n"
               "`staff --version` prints the version and the git commit.\n");
}

}  // namespace

int dispatch(std::span<const Command> commands, int argc, char** argv) {
  if (argc < 2 || std::strcmp(argv[1], "--help") == 0 || std::strcmp(argv[1], "-h") == 0 ||
      (std::strcmp(argv[1], "help") == 0 && argc == 2)) {
    usage(commands, argc < 2 ? stderr : stdout);
    return argc < 2 ? 2 : 0;
  }
  if (std::strcmp(argv[1], "--version") == 0) {
    std::printf("%s\n", versionLine("staff").c_str());
    return 0;
  }
  // `staff help CMD` is `staff CMD --help`.
  char helpFlag[] = "--help";
  char* helpArgv[] = {argv[0], argc > 2 ? argv[2] : nullptr, helpFlag, nullptr};
  if (std::strcmp(argv[1], "help") == 0) {
    if (argc > 3) {
      std::fprintf(stderr, "staff help: one command at most (staff help <command>)\n");
      return 2;
    }
    argc = 3;
    argv = helpArgv;
  }
  for (const auto& c : commands) {
    if (std::strcmp(argv[1], c.name) == 0) {
      try {
        return c.run(argc, argv);
      } catch (const UsageError& e) {
        std::fprintf(stderr, "staff %s: %s (see staff %s --help)\n", c.name, e.what(), c.name);
        return 2;
      } catch (const core::ConfigError& e) {
        std::fprintf(stderr, "staff %s: configuration error: %s\n", c.name, e.what());
        return 2;
      } catch (const std::exception& e) {
        std::fprintf(stderr, "staff %s: %s\n", c.name, e.what());
        return 1;
      }
    }
  }
  std::fprintf(stderr, "staff: unknown command '%s'\n", argv[1]);
  usage(commands, stderr);
  return 2;
}

}  // namespace staff::cli
