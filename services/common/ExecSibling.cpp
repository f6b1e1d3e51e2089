// execSibling: exec(2) of a program installed beside this one.
#include "common/ExecSibling.hpp"

#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <string>
#include <system_error>

namespace staff::cli {

int execSibling(const char* name, char** argv) {
  std::error_code ec;
  const auto self = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (ec) {
    std::fprintf(stderr, "staff: cannot find this executable's directory (/proc/self/exe): %s\n",
                 ec.message().c_str());
    return 127;
  }
  const std::string path = (self.parent_path() / name).string();
  argv[0] = const_cast<char*>(path.c_str());
  ::execv(path.c_str(), argv);
  std::fprintf(stderr, "staff: cannot run %s: %s (it is installed beside staff)\n", path.c_str(),
               std::strerror(errno));
  return 127;
}

}  // namespace staff::cli
