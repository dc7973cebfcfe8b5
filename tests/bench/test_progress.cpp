// Progress on long work: the heartbeat line a long solve prints, and the suite's status of the run in
// progress (bench/lib/suite_runner.hpp, RunningStatus), which shows the child's latest heartbeat from its log.
// Times are given, not measured: no clock is read.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "bench/lib/pipeline.hpp"
#include "bench/lib/suite_runner.hpp"

namespace tb::test_progress {
namespace fs = std::filesystem;

TEST(Heartbeat, LineNamesTheNlpIterationFiguresAndElapsedTime) {
  IterationRecord it;
  it.iter = 120;
  it.objective = 95536.593;
  it.primal_inf = 1.2e-3;
  it.dual_inf = 3.4e-2;
  EXPECT_EQ(heartbeat_line("(26)", it, 12.04),
            "heartbeat (26): iteration 120, f = 95536.6, primal_inf 1.2e-03, dual_inf 3.4e-02, 12.0 s");
  it.dual_inf = std::nan("");  // SLSQP reports none
  EXPECT_EQ(heartbeat_line("(14)", it, 4), "heartbeat (14): iteration 120, f = 95536.6, primal_inf 1.2e-03, 4.0 s");
}

TEST(RunningStatus, PlainLinesEveryTenSecondsThenEveryMinuteWithTheLatestHeartbeat) {
  const fs::path log = fs::temp_directory_path() / ("tb_test_progress_" + std::to_string(::getpid()) + ".txt");
  {
    std::ofstream out(log);
    out << "banner\nheartbeat (26): iteration 3, f = 1, primal_inf 1.0e-01, 2.0 s\n"
        << "heartbeat (26): iteration 9, f = 0.5, primal_inf 1.0e-03, 4.0 s\nheartbeat (26): itera";  // a line being written
  }
  suite::RunningStatus status(/*terminal=*/false, "[2/5] paper-a2_ipopt", log.string());
  EXPECT_EQ(status.line(75), "[2/5] paper-a2_ipopt running 1:15 (heartbeat (26): iteration 9, f = 0.5, primal_inf 1.0e-03, 4.0 s)");
  testing::internal::CaptureStderr();
  for (double t : {5.0, 10.0, 15.0, 20.5, 30.0, 40.0, 50.0, 60.0, 90.0, 120.0, 170.0, 180.0}) status(t);
  status.clear();  // nothing to clear off a plain stream
  const std::string err = testing::internal::GetCapturedStderr();
  std::vector<std::string> lines;
  std::istringstream in(err);
  for (std::string l; std::getline(in, l);) lines.push_back(l);
  // 10, 20.5, 30, 40, 50, 60, then 120 and 180: not at 5, 15, 90 or 170.
  ASSERT_EQ(lines.size(), 8u) << err;
  EXPECT_EQ(lines[0].rfind("[2/5] paper-a2_ipopt running 0:10 (heartbeat (26): iteration 9", 0), 0u) << lines[0];
  EXPECT_EQ(lines[6].rfind("[2/5] paper-a2_ipopt running 2:00", 0), 0u) << lines[6];
  EXPECT_EQ(lines[7].rfind("[2/5] paper-a2_ipopt running 3:00", 0), 0u) << lines[7];
  EXPECT_EQ(err.find('\r'), std::string::npos);
  fs::remove(log);
}

TEST(RunningStatus, OnATerminalOneLineRedrawnInPlaceAndCleared) {
  suite::RunningStatus status(/*terminal=*/true, "[1/1] r", "/nonexistent/log.txt");
  EXPECT_EQ(status.line(3), "[1/1] r running 0:03");  // no log yet: no heartbeat
  testing::internal::CaptureStderr();
  status(0.5);
  status(1.0);
  status(1.5);
  status(2.0);
  status.clear();
  const std::string err = testing::internal::GetCapturedStderr();
  EXPECT_EQ(err, "\r\033[K[1/1] r running 0:01\r\033[K[1/1] r running 0:02\r\033[K");
}

}  // namespace tb::test_progress
