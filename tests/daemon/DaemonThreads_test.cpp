// Daemon in-process: no exception escapes one of its threads (issue 17 item 5). A worker that
// throws stops the daemon with exit status 1 and a log line naming the spacecraft, instead of
// std::terminate (which ends the test program: this test fails on the code before the guard).
#include <gtest/gtest.h>

#include <stdexcept>
#include <string>

#include "daemon/Daemon.hpp"
#include "support/TestSupport.hpp"

namespace staff::transport {
namespace {

DaemonOptions replayOptions(const test::TempDir& dir) {
  DaemonOptions opt;
  opt.config = defaultDaemonConfig(STAFF_SOURCE_DIR "/config");
  opt.config.publisher.endpoint = "tcp://127.0.0.1:*";
  opt.config.metrics.http = HttpEndpoint::kNone;
  opt.replayFile = dir.file("in.dwp");
  test::writeBytes(*opt.replayFile, test::concatenate(test::makeStream(20)));
  opt.replay.speed = kMaxSpeed;
  opt.version = "test";
  return opt;
}

TEST(DaemonThreads, AWorkerExceptionStopsTheDaemonWithStatusOneNamingTheSpacecraft) {
  test::TempDir dir;
  DaemonOptions opt = replayOptions(dir);
  int items = 0;
  opt.beforeWorkItem = [&items](int sc) {
    if (sc == 1 && ++items == 5) throw std::runtime_error("injected pipeline failure");
  };
  testing::internal::CaptureStderr();
  int status = 0;
  std::string failure;
  {
    Daemon d(std::move(opt));
    status = d.run();
    failure = d.failure();
  }
  const std::string log = testing::internal::GetCapturedStderr();
  EXPECT_EQ(status, 1);
  EXPECT_NE(failure.find("worker sc1 failed: injected pipeline failure"), std::string::npos)
      << failure;
  EXPECT_NE(log.find("thread_failed"), std::string::npos) << log;
  EXPECT_NE(log.find("injected pipeline failure"), std::string::npos) << log;
  EXPECT_GE(items, 5);
}

TEST(DaemonThreads, ACleanReplayStillEndsWithStatusZero) {
  test::TempDir dir;
  DaemonOptions opt = replayOptions(dir);
  int items = 0;
  opt.beforeWorkItem = [&items](int) { ++items; };
  testing::internal::CaptureStderr();
  Daemon d(std::move(opt));
  const int status = d.run();
  const std::string log = testing::internal::GetCapturedStderr();
  EXPECT_EQ(status, 0) << d.failure();
  EXPECT_EQ(log.find("thread_failed"), std::string::npos) << log;
  EXPECT_GT(items, 5);
}

}  // namespace
}  // namespace staff::transport
