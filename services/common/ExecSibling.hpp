// Git-style helper programs: `staff` runs the commands that need ZeroMQ from staff-net, the
// executable beside it, so that the batch tool itself links no network library.
#pragma once

namespace staff::cli {

// Replaces this process by the executable `name` in this executable's directory (/proc/self/exe),
// with the same arguments (argv[0] becomes its path). Returns only when that fails: prints why
// and returns 127 (the shell's "command not found").
int execSibling(const char* name, char** argv);

}  // namespace staff::cli
