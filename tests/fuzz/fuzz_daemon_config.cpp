// libFuzzer target for the staffd configuration loader: arbitrary text as a configuration file
// through loadDaemonConfig. The only permitted failure is a ConfigFileError (the file:line:column
// message with a fix); a file that loads must print an effective configuration that loads again
// to the same effective configuration (the --check-config output is itself a valid file).
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include "config/DaemonConfig.hpp"
#include "core/Error.hpp"

namespace {

// One file per fuzzing process (parallel jobs must not share it), on tmpfs when there is one.
const std::string& scratchPath(const char* name) {
  static const std::string dir = std::filesystem::exists("/dev/shm") ? "/dev/shm" : "/tmp";
  static std::string paths[2];
  std::string& p = paths[name[0] == 'a' ? 0 : 1];
  if (p.empty())
    p = dir + "/staff_fuzz_config_" + std::to_string(::getpid()) + "_" + name + ".textproto";
  return p;
}

void writeText(const std::string& path, const char* data, std::size_t size) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(data, static_cast<std::streamsize>(size));
  STAFF_ASSERT(out.good(), "the scratch configuration file can be written");
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string& first = scratchPath("a");
  writeText(first, reinterpret_cast<const char*>(data), size);
  std::string effective;
  try {
    const staff::transport::DaemonConfig c = staff::transport::loadDaemonConfig(first);
    effective = staff::transport::effectiveConfigText(c);
  } catch (const staff::transport::ConfigFileError& e) {
    STAFF_ASSERT(std::string(e.what()).find("(fix: ") != std::string::npos,
                 "every error names a fix");
    return 0;
  }
  // Round trip: the effective configuration is a valid configuration with the same effect.
  const std::string& second = scratchPath("b");
  writeText(second, effective.data(), effective.size());
  std::string again;
  try {
    again = staff::transport::effectiveConfigText(staff::transport::loadDaemonConfig(second));
  } catch (const staff::transport::ConfigFileError& e) {
    std::fprintf(stderr, "effective configuration does not load again: %s\n--- effective:\n%s\n",
                 e.what(), effective.c_str());
    std::abort();
  }
  if (again != effective) {
    std::fprintf(stderr,
                 "effective configuration is not a fixed point\n--- first:\n%s\n--- second:\n%s\n",
                 effective.c_str(), again.c_str());
    std::abort();
  }
  return 0;
}
