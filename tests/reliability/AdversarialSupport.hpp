// Helpers of the issue 19 tests (journal damage, stops, wrong input, configuration paths): the
// binaries under test (overridable, so that the same tests run against another build, e.g. main's,
// to show that they fail there), a journalled staffd rig, the per-run accounting of what a
// subscriber saw, a private mount namespace for tmpfs mounts, and the stop-time bound.
#pragma once

#include <gtest/gtest.h>
#include <sched.h>
#include <sys/mount.h>

#include <cerrno>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "daemon/StaffdClients.hpp"
#include "pipeline/AnalyticStream.hpp"
#include "transport/TransportTestSupport.hpp"

namespace staff::adversarial {

using namespace std::chrono_literals;
using transport::test::ChildProcess;
using transport::test::TempDir;
using transport::test::waitFor;

// STAFF_TEST_STAFFD / STAFF_TEST_STAFF replace the binaries of this build (docs/reliability.md,
// "Adversarial test": how the "before" column was measured against main's build).
inline std::string staffdBin() {
  const char* e = std::getenv("STAFF_TEST_STAFFD");
  return e && *e ? e : STAFFD_BIN;
}
inline std::string staffBin() {
  const char* e = std::getenv("STAFF_TEST_STAFF");
  return e && *e ? e : STAFF_CLI;
}

// SIGTERM must stop staffd within 1 s (issue 19 item 4). Sanitizer builds run several times
// slower (TSan 5-15x): there the bound is 5 s, and the measured time is printed either way.
#if defined(__SANITIZE_THREAD__) || defined(__SANITIZE_ADDRESS__)
inline constexpr auto kStopBound = 5000ms;
#elif defined(__has_feature)
#if __has_feature(thread_sanitizer) || __has_feature(address_sanitizer)
inline constexpr auto kStopBound = 5000ms;
#else
inline constexpr auto kStopBound = 1000ms;
#endif
#else
inline constexpr auto kStopBound = 1000ms;
#endif

// NBR 50 s, HBR 20 s, NBR 30 s after a 5 s gap, the attitude from 15 s on (the journal test's).
inline pipeline::testing::StreamOut journalStream() {
  using cd = std::complex<double>;
  pipeline::testing::StreamSpec spec;
  spec.segments = {{core::BitRate::kNbr, 50.0, 0.0},
                   {core::BitRate::kHbr, 20.0, 0.0},
                   {core::BitRate::kNbr, 30.0, 5.0}};
  spec.attitudeAtS = 15.0;
  spec.tones = {{Eigen::Vector3cd(cd(25, 0), cd(-10, 0), cd(5, 0)), 0.0}};
  const frames::FrameChain chain{frames::FrameChainConfig{}};
  return pipeline::testing::makeStream(spec, chain);
}

// The last status message a subscriber received (nullopt before the first).
inline std::optional<v1::Status> lastStatus(test::CollectingSub& sub) {
  const auto p = sub.payloads("staff.status");
  if (p.empty()) return std::nullopt;
  v1::Status s;
  if (!s.ParseFromString(p.back())) return std::nullopt;
  return s;
}

// What one run id published, as a subscriber saw it.
struct RunView {
  std::map<std::string, std::vector<std::uint64_t>> sequences;  // topic -> header.sequence in order
  std::vector<std::pair<std::uint64_t, std::uint64_t>> sr2;  // [first, end) index ranges in order
  std::vector<v1::Event> events;
};

// Messages grouped by run id, in arrival order. A retained topic (status, DC) is re-sent to a late
// joiner with the same sequence: an immediate repeat of the last number is not counted twice.
inline std::map<std::string, RunView> byRun(
    const std::map<std::string, std::vector<std::string>>& all) {
  std::map<std::string, RunView> runs;
  for (const auto& [topic, payloads] : all) {
    for (const auto& p : payloads) {
      const v1::Header h = test::headerOf(topic, p);
      RunView& r = runs[h.run_id()];
      auto& seq = r.sequences[topic];
      if (!seq.empty() && seq.back() == h.sequence()) continue;
      seq.push_back(h.sequence());
      if (topic.ends_with(".wf.sr2")) {
        v1::WaveformBlock b;
        if (b.ParseFromString(p))
          r.sr2.emplace_back(h.first_sample_index(),
                             h.first_sample_index() + static_cast<std::uint64_t>(b.bx_nt_size()));
      } else if (topic.ends_with(".event")) {
        v1::Event e;
        if (e.ParseFromString(p)) r.events.push_back(e);
      }
    }
  }
  return runs;
}

struct Repeats {
  std::uint64_t sequences = 0;  // sequence numbers seen again under the same run id and topic
  std::uint64_t indices = 0;    // SR2 sample indices published again under the same run id
};

// Counts what a run published twice: the acceptance "never an index or sequence number twice under
// one run id" (issue 19 item 3).
inline Repeats repeatsOf(const RunView& r) {
  Repeats out;
  for (const auto& [topic, seqs] : r.sequences) {
    std::set<std::uint64_t> seen;
    for (const auto s : seqs) out.sequences += !seen.insert(s).second;
  }
  std::map<std::uint64_t, std::uint64_t> covered;  // first -> end, merged
  for (const auto& [a, b] : r.sr2) {
    for (std::uint64_t i = a; i < b;) {
      auto it = covered.upper_bound(i);
      if (it != covered.begin() && std::prev(it)->second > i) {  // i is inside a covered range
        const std::uint64_t stop = std::min(b, std::prev(it)->second);
        out.indices += stop - i;
        i = stop;
        continue;
      }
      const std::uint64_t stop = it == covered.end() ? b : std::min(b, it->first);
      covered[i] = stop;
      i = stop;
    }
  }
  return out;
}

// A private mount namespace for this test process (the mounts vanish with it; children inherit
// it). False when the kernel or the container does not allow it: the caller skips.
inline bool privateMountNamespace(std::string& why) {
  if (::unshare(CLONE_NEWNS) != 0) {
    why = std::string("unshare(CLONE_NEWNS): ") + std::strerror(errno);
    return false;
  }
  if (::mount(nullptr, "/", nullptr, MS_REC | MS_PRIVATE, nullptr) != 0) {
    why = std::string("mount --make-rprivate /: ") + std::strerror(errno);
    return false;
  }
  return true;
}

// A tmpfs mounted on `dir` for the scope, unmounted before `dir` is removed.
class ScopedTmpfs {
 public:
  ScopedTmpfs(const std::string& dir, const std::string& options, unsigned long flags = 0)
      : dir_(dir) {
    ok_ = ::mount("tmpfs", dir.c_str(), "tmpfs", flags, options.c_str()) == 0;
    if (!ok_) error_ = std::strerror(errno);
  }
  ~ScopedTmpfs() {
    if (ok_) ::umount2(dir_.c_str(), MNT_DETACH);
  }
  ScopedTmpfs(const ScopedTmpfs&) = delete;
  ScopedTmpfs& operator=(const ScopedTmpfs&) = delete;
  bool ok() const { return ok_; }
  const std::string& error() const { return error_; }
  bool remount(const std::string& options) {
    return ::mount("tmpfs", dir_.c_str(), "tmpfs", MS_REMOUNT, options.c_str()) == 0;
  }

 private:
  std::string dir_;
  bool ok_ = false;
  std::string error_;
};

}  // namespace staff::adversarial
