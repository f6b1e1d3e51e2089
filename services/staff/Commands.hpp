// The staff subcommands (git style: `staff <command> ...`). Each returns the process exit status.
#pragma once

#include "staff/SimOutput.hpp"

namespace staff::cli {

int decodeCommand(int argc, char** argv);
int tfModelCommand(int argc, char** argv);
int tfResponseCommand(int argc, char** argv);
int framesCommand(int argc, char** argv);
int replayCommand(int argc, char** argv);
int recordCommand(int argc, char** argv);
int tapCommand(int argc, char** argv);
int calibrateCommand(int argc, char** argv);
// `staff sim`: `live` makes the --to output (staff-net); nullptr: --to execs staff-net.
int simCommand(int argc, char** argv, SimLiveOutputFactory live);
int simLiveCommand(int argc, char** argv);  // staff-net: simCommand with the PUSH output
int keygenCommand(int argc, char** argv);
int controlCommand(int argc, char** argv);  // staff-net
int monitorsCommand(int argc, char** argv);

}  // namespace staff::cli
