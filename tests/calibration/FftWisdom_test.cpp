// Tests of the FFTW wisdom file (calibration/Fft.hpp): a second run plans nothing new; a corrupt,
// foreign or unreadable file is ignored with a warning and replaced; concurrent writers never
// leave a partial file.
#include <fftw3.h>
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "calibration/Fft.hpp"

namespace staff::calibration {
namespace {

using Kind = WisdomFileStatus::Kind;

std::string fresh(const std::string& name) {
  const std::string p =
      testing::TempDir() + "/wisdom_test_" + name + "_" + std::to_string(::getpid());
  std::filesystem::remove_all(p);
  return p;
}

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

std::string header(const std::string& build, const std::string& machine) {
  return "staff-sc fftw wisdom v1\nbuild: " + build + "\nmachine: " + machine + "\n";
}

TEST(FftWisdom, FirstRunWritesTheFileASecondRunPlansNothingNew) {
  const std::string path = fresh("second") + "/staff/fftw-wisdom";  // directories made on save
  fftw_forget_wisdom();
  EXPECT_EQ(importWisdomFile(path).kind, Kind::kAbsent);
  { RealFft a(120, FftEffort::kMeasure); }
  const auto first = exportWisdomFile(path);
  EXPECT_TRUE(first.written) << first.message;
  const std::string text = slurp(path);
  EXPECT_EQ(text.rfind(header(wisdomBuildId(), wisdomMachineId()), 0), 0u) << text.substr(0, 200);
  EXPECT_NE(text.find("fftw_wisdom"), std::string::npos);

  // A new process: no wisdom in memory, the file imported, the same plans made.
  fftw_forget_wisdom();
  const auto loaded = importWisdomFile(path);
  EXPECT_EQ(loaded.kind, Kind::kLoaded) << loaded.message;
  EXPECT_FALSE(loaded.warning());
  { RealFft a(120, FftEffort::kMeasure); }
  const auto second = exportWisdomFile(path);
  EXPECT_FALSE(second.written) << second.message;
  EXPECT_FALSE(second.failed);
  EXPECT_EQ(slurp(path), text);
  // A size not planned before is new: the file grows.
  { RealFft b(126, FftEffort::kMeasure); }
  EXPECT_TRUE(exportWisdomFile(path).written);
  EXPECT_GT(slurp(path).size(), text.size());
}

TEST(FftWisdom, CorruptForeignOrUnreadableFilesAreIgnoredWithAWarningAndReplaced) {
  fftw_forget_wisdom();
  { RealFft a(48, FftEffort::kMeasure); }
  char* own = fftw_export_wisdom_to_string();
  const std::string fftwText = own;
  free(own);
  struct Case {
    const char* name;
    std::string content;
    Kind kind;
  };
  const std::string ours = header(wisdomBuildId(), wisdomMachineId());
  const std::vector<Case> cases{
      {"garbage", "\x01\x02 not a wisdom file at all", Kind::kCorrupt},
      {"plain_fftw", fftwText, Kind::kCorrupt},  // FFTW's own text without this program's header
      {"truncated", ours + fftwText.substr(0, fftwText.size() / 2), Kind::kCorrupt},
      {"edited", ours + "(fftw-3.3.10 fftw_wisdom #x00000000 #x1 #x2 #x3\n (nonsense))\n",
       Kind::kCorrupt},
      {"other_build", header("fftw-9.9.9 cc-other", wisdomMachineId()) + fftwText,
       Kind::kOtherBuild},
      {"other_machine",
       header(wisdomBuildId(), "SomeVendor Another CPU, cpu flags sha256 0000") + fftwText,
       Kind::kOtherMachine},
  };
  for (const Case& c : cases) {
    const std::string path = fresh(c.name);
    std::ofstream(path, std::ios::binary) << c.content;
    fftw_forget_wisdom();
    const auto st = importWisdomFile(path);
    EXPECT_EQ(st.kind, c.kind) << c.name << ": " << st.message;
    EXPECT_TRUE(st.warning()) << c.name;
    EXPECT_NE(st.message.find(path), std::string::npos) << c.name;
    char* after = fftw_export_wisdom_to_string();
    const std::string afterText = after;
    free(after);
    EXPECT_EQ(afterText.find("(nonsense)"), std::string::npos)
        << c.name << ": nothing of the file was kept";
    { RealFft a(48, FftEffort::kMeasure); }  // planning still works
    EXPECT_TRUE(exportWisdomFile(path).written) << c.name;
    fftw_forget_wisdom();
    EXPECT_EQ(importWisdomFile(path).kind, Kind::kLoaded) << c.name << ": replaced by a valid file";
  }
  const std::string dir = fresh("a_directory");
  std::filesystem::create_directories(dir);
  EXPECT_EQ(importWisdomFile(dir).kind, Kind::kUnreadable);
  EXPECT_TRUE(exportWisdomFile(dir).failed);
}

TEST(FftWisdom, ConcurrentWritersNeverLeaveAPartialFile) {
  const std::string path = fresh("concurrent");
  std::vector<pid_t> children;
  for (int c = 0; c < 4; ++c) {
    const pid_t pid = fork();
    ASSERT_GE(pid, 0);
    if (pid == 0) {
      bool ok = true;
      for (int j = 0; j < 6; ++j) {
        { RealFft a(16 + 2 * (6 * c + j), FftEffort::kMeasure); }
        ok = ok && !exportWisdomFile(path).failed;
      }
      _exit(ok ? 0 : 1);
    }
    children.push_back(pid);
  }
  int corrupt = 0, reads = 0;
  for (int i = 0; i < 100; ++i) {
    if (!std::filesystem::exists(path)) continue;
    fftw_forget_wisdom();
    const auto st = importWisdomFile(path);
    corrupt += st.kind != Kind::kLoaded;
    ++reads;
  }
  for (pid_t pid : children) {
    int status = 0;
    waitpid(pid, &status, 0);
    EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0);
  }
  EXPECT_EQ(corrupt, 0) << "of " << reads << " reads while four processes wrote";
  fftw_forget_wisdom();
  EXPECT_EQ(importWisdomFile(path).kind, Kind::kLoaded);
  for (const auto& e :
       std::filesystem::directory_iterator(std::filesystem::path(path).parent_path()))
    EXPECT_EQ(e.path().string().find(path + ".tmp"), std::string::npos)
        << "temporary left: " << e.path();
}

TEST(FftWisdom, DefaultPathUnderTheCacheDirectory) {
  const char* oldXdg = std::getenv("XDG_CACHE_HOME");
  const std::string saved = oldXdg ? oldXdg : "";
  const char* oldHome = std::getenv("HOME");
  const std::string savedHome = oldHome ? oldHome : "";
  setenv("XDG_CACHE_HOME", "/some/cache", 1);
  EXPECT_EQ(defaultWisdomPath(), "/some/cache/staff/fftw-wisdom");
  EXPECT_EQ(resolveWisdomPath(""), "/some/cache/staff/fftw-wisdom");
  unsetenv("XDG_CACHE_HOME");
  setenv("HOME", "/home/someone", 1);
  EXPECT_EQ(defaultWisdomPath(), "/home/someone/.cache/staff/fftw-wisdom");
  EXPECT_EQ(resolveWisdomPath("off"), "");
  EXPECT_EQ(resolveWisdomPath("/x/w"), "/x/w");
  EXPECT_EQ(importWisdomFile("").kind, Kind::kDisabled);
  EXPECT_FALSE(exportWisdomFile("").written);
  if (oldXdg) setenv("XDG_CACHE_HOME", saved.c_str(), 1);
  if (oldHome) setenv("HOME", savedHome.c_str(), 1);
}

// A RealFft made with one direction (FftDirections, the overlap-save correlator's two sizes) gives
// the bits of the same direction of a RealFft with both plans: FFTW_ESTIMATE chooses a plan from
// the problem alone, so the plans not made change nothing in the outputs. The other direction is
// refused.
TEST(RealFft, OneDirectionGivesTheBitsOfBothDirectionsPlans) {
  for (const int n : {1024, 8192, 16384, 2560}) {
    const RealFft both(n), forward(n, FftEffort::kEstimate, FftDirections::kForward),
        inverse(n, FftEffort::kEstimate, FftDirections::kInverse);
    AlignedBuffer<double> x(static_cast<std::size_t>(n)), y1(x.size()), y2(x.size());
    for (int i = 0; i < n; ++i) x[static_cast<std::size_t>(i)] = std::sin(0.37 * i) + 1e-3 * i;
    AlignedBuffer<std::complex<double>> s1(static_cast<std::size_t>(n / 2 + 1)), s2(s1.size());
    both.forward(x.data(), s1.data());
    forward.forward(x.data(), s2.data());
    ASSERT_EQ(std::memcmp(s1.data(), s2.data(), s1.size() * sizeof(s1[0])), 0) << n;
    AlignedBuffer<std::complex<double>> c2(s1.size());
    std::memcpy(c2.data(), s1.data(), s1.size() * sizeof(s1[0]));
    both.inverse(s1.data(), y1.data());  // destroys s1
    inverse.inverse(c2.data(), y2.data());
    ASSERT_EQ(std::memcmp(y1.data(), y2.data(), y1.size() * sizeof(double)), 0) << n;
    EXPECT_NEAR(y1[7], n * x[7], 1e-9 * n) << "the round trip is n x";
  }
  const RealFft forward(64, FftEffort::kEstimate, FftDirections::kForward);
  AlignedBuffer<double> r(64);
  AlignedBuffer<std::complex<double>> c(33);
  EXPECT_DEATH(forward.inverse(c.data(), r.data()), "inverse plan");
  const RealFft inverse(64, FftEffort::kEstimate, FftDirections::kInverse);
  EXPECT_DEATH(inverse.forward(r.data(), c.data()), "forward plan");
}

}  // namespace
}  // namespace staff::calibration
