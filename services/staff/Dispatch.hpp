// The subcommand table of `staff` and of staff-net, and what both do with argv[1]: usage, the
// command, its exit status (2 for a usage or configuration error, 1 for a failure).
#pragma once

#include <span>

namespace staff::cli {

struct Command {
  const char* name;
  int (*run)(int, char**);
  const char* summary;
};

int dispatch(std::span<const Command> commands, int argc, char** argv);

}  // namespace staff::cli
