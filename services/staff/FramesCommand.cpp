// staff frames: print frame matrices from staff_frames (wiring only: parse, call, print).
#include <cstdio>
#include <cstring>
#include <string>

#include "common/Args.hpp"
#include "frames/AttitudeHistory.hpp"
#include "frames/GeiToGse.hpp"
#include "frames/Sr2ToGse.hpp"
#include "staff/Commands.hpp"

namespace staff::cli {
namespace {

constexpr const char* kHelp = R"(usage: staff frames gei2gse --time UTC
       staff frames sr2-axes --time UTC --ra DEG --dec DEG

gei2gse   prints the 3x3 rotation from GEI J2000 to GSE at the time: three rows, components
          separated by spaces (B_GSE = M B_GEI_J2000).
sr2-axes  prints the SR2 X, Y and Z axes in GSE, one axis per line, for a spin axis at right
          ascension and declination DEG (GEI J2000, as in the attitude packets, ICD 6).

  --time UTC   UTC as ISO 8601, e.g. 2004-08-12T11:00:00Z (leap seconds from ERFA)
  --ra DEG     spin axis right ascension, degrees
  --dec DEG    spin axis declination, degrees, -90..90

Numbers have 12 significant digits. Conventions: docs/frames.md (ICD 9).
)";

core::Tt2000Ns timeFromArgs(const Args& args) {
  const std::string text = args.require("time");
  const auto t = core::parseUtcIso(text);
  if (!t)
    throw UsageError("--time needs UTC like 2004-08-12T11:00:00Z (1972-2100), got '" + text + "'");
  return *t;
}

double numberFromArgs(const Args& args, const char* name) {
  (void)args.require(name);
  return args.number(name, 0.0);
}

// Adding 0.0 prints an exact negative zero as 0.
void printRow(double a, double b, double c) {
  std::printf("%.12g %.12g %.12g\n", a + 0.0, b + 0.0, c + 0.0);
}

}  // namespace

int framesCommand(int argc, char** argv) {
  if (argc < 3 || std::strcmp(argv[2], "--help") == 0 || std::strcmp(argv[2], "-h") == 0) {
    std::fputs(kHelp, argc < 3 ? stderr : stdout);
    return argc < 3 ? 2 : 0;
  }
  const std::string sub = argv[2];
  Args args(argc, argv, 3, {"help"}, {"time", "ra", "dec"});
  if (args.flag("help")) {
    std::fputs(kHelp, stdout);
    return 0;
  }
  if (!args.positionals().empty())
    throw UsageError("unexpected argument '" + args.positionals()[0] + "'");
  if (sub == "gei2gse") {
    const Eigen::Matrix3d m = frames::GeiToGse(timeFromArgs(args)).geiJ2000ToGse().matrix();
    for (int i = 0; i < 3; ++i) printRow(m(i, 0), m(i, 1), m(i, 2));
    return 0;
  }
  if (sub == "sr2-axes") {
    const core::Tt2000Ns t = timeFromArgs(args);
    const double ra = numberFromArgs(args, "ra"), dec = numberFromArgs(args, "dec");
    if (!(dec >= -90.0 && dec <= 90.0)) throw UsageError("--dec must be within -90..90 degrees");
    const auto spinGse = frames::GeiToGse(t).geiJ2000ToGse() * frames::unitVectorFromRaDec(ra, dec);
    const auto m = frames::sr2ToGse(spinGse);
    if (!m) {
      std::fprintf(stderr,
                   "staff frames: the spin axis is within %.3g rad of the Earth-Sun line at that "
                   "time: SR2 X is undefined\n",
                   frames::kMinSpinSunSine);
      return 1;
    }
    for (int axis = 0; axis < 3; ++axis)
      printRow(m->matrix()(0, axis), m->matrix()(1, axis), m->matrix()(2, axis));
    return 0;
  }
  throw UsageError("unknown frames command '" + sub + "': give gei2gse or sr2-axes");
}

}  // namespace staff::cli
