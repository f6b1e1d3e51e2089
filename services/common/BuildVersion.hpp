// The version line of every executable (`--version`): the project version and the git commit it
// was built from ("-dirty": uncommitted changes; "unknown": built without git).
#pragma once

#include <string>

namespace staff::cli {

// "PROGRAM 0.1.0 (git 982a53ee8888)".
std::string versionLine(const std::string& program);
// "0.1.0+982a53ee8888": the version with its commit, as the daemon reports it.
std::string versionWithCommit();

}  // namespace staff::cli
