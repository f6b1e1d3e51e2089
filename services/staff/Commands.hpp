// The staff subcommands (git style: `staff <command> ...`). Each returns the process exit status.
#pragma once

namespace staff::cli {

int decodeCommand(int argc, char** argv);
int tfModelCommand(int argc, char** argv);
int framesCommand(int argc, char** argv);
int replayCommand(int argc, char** argv);
int recordCommand(int argc, char** argv);
int tapCommand(int argc, char** argv);
int calibrateCommand(int argc, char** argv);
int simCommand(int argc, char** argv);
int keygenCommand(int argc, char** argv);
int monitorsCommand(int argc, char** argv);

}  // namespace staff::cli
