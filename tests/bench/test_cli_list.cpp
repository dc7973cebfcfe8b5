// `throwbench list KIND`, the names in the one-line errors for unknown names, `--version`'s build-time
// commit (cmake/VersionInfo.cmake), and max-range's word on where its search ended.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include "bench/cli/commands.hpp"
#include "bench/lib/max_range.hpp"
#include "bench/lib/suite_csv.hpp"

namespace tb::test_cli_list {
namespace fs = std::filesystem;

struct Output {
  int rc;
  std::string out, err;
};

Output run(int (*cmd)(const std::vector<std::string>&), const std::vector<std::string>& args) {
  testing::internal::CaptureStdout();
  testing::internal::CaptureStderr();
  const int rc = cmd(args);
  Output o{rc, testing::internal::GetCapturedStdout(), testing::internal::GetCapturedStderr()};
  return o;
}

// The first word of every line.
std::vector<std::string> names(const std::string& text) {
  std::vector<std::string> n;
  std::istringstream in(text);
  for (std::string l; std::getline(in, l);) n.push_back(l.substr(0, l.find(' ')));
  return n;
}

TEST(CliList, ListsTheNamesEachKindAccepts) {
  const Output b = run(cli::run_list, {"backends"});
  ASSERT_EQ(b.rc, 0) << b.err;
  EXPECT_EQ(names(b.out), (std::vector<std::string>{"ipopt", "slsqp", "sqp"}));
  EXPECT_NE(b.out.find("its own quasi-Newton"), std::string::npos) << b.out;  // slsqp

  const Output i = run(cli::run_list, {"integrators"});
  ASSERT_EQ(i.rc, 0);
  EXPECT_EQ(names(i.out), (std::vector<std::string>{"rk4", "cvodes"}));

  const Output r = run(cli::run_list, {"robots"});
  ASSERT_EQ(r.rc, 0);
  EXPECT_EQ(names(r.out), (std::vector<std::string>{"paper-mm"}));

  const Output s = run(cli::run_list, {"scenarios"});
  ASSERT_EQ(s.rc, 0) << s.err;
  const std::vector<std::string> sn = names(s.out);
  EXPECT_EQ(sn.size(), 11u);
  EXPECT_NE(std::find(sn.begin(), sn.end(), "paper-a2"), sn.end());
  EXPECT_NE(s.out.find("paper-a2                     approach 2, goal 13 m, robot paper-mm, bounds (28)"),
            std::string::npos)
      << s.out;

  const Output m = run(cli::run_list, {"matrices"});
  ASSERT_EQ(m.rc, 0) << m.err;
  const std::vector<std::string> mn = names(m.out);
  EXPECT_NE(std::find(mn.begin(), mn.end(), "quick"), mn.end());
  EXPECT_NE(std::find(mn.begin(), mn.end(), "backends"), mn.end());

  const Output bad = run(cli::run_list, {"solvers"});
  EXPECT_EQ(bad.rc, 2);
  EXPECT_NE(bad.err.find("throwbench list: kind: solvers not in"), std::string::npos) << bad.err;
}

TEST(CliList, UnknownNamesListTheKnownOnes) {
  const Output m = run(cli::run_suite, {"--matrix", "nosuch"});
  EXPECT_EQ(m.rc, 2);
  EXPECT_NE(m.err.find("--matrix: no such file or built-in matrix 'nosuch' (built-in: backends,"), std::string::npos)
      << m.err;
  EXPECT_EQ(std::count(m.err.begin(), m.err.end(), '\n'), 1);

  const Output s = run(cli::run_solve, {"--scenario", "nosuch"});
  EXPECT_EQ(s.rc, 2);
  EXPECT_NE(s.err.find("--scenario: nosuch: no such scenario file or built-in scenario (built-in: aggressive-c1-s1,"),
            std::string::npos)
      << s.err;
  const Output ms = run(cli::run_max_range, {"--scenario", "nosuch"});
  EXPECT_EQ(ms.rc, 2);
  EXPECT_NE(ms.err.find("--scenario: nosuch: no such scenario file"), std::string::npos) << ms.err;

  const Output r = run(cli::run_model, {"--x", "9.3647,1.4062,1.57,0,0,0", "--u", "hold", "--robot", "nosuch"});
  EXPECT_EQ(r.rc, 2);
  EXPECT_NE(r.err.find("nosuch: no such robot file or built-in robot (built-in: paper-mm)"), std::string::npos)
      << r.err;

  for (const auto& [flag, known] : {std::pair<std::string, std::string>{"--backend", "ipopt, slsqp, sqp"},
                                    {"--integrator", "rk4, cvodes"}}) {
    const Output e = run(cli::run_max_range, {"--scenario", "paper-a2", flag, "nosuch"});
    EXPECT_EQ(e.rc, 2);
    EXPECT_NE(e.err.find(flag + ": unknown"), std::string::npos) << e.err;
    EXPECT_NE(e.err.find("(known: " + known + ")"), std::string::npos) << e.err;
  }
}

// max-range says whether its largest goal is the largest reachable one or where --stop ended the search.
TEST(MaxRangeEnd, SaysWhetherTheSearchStoppedAtStopOrAtAFailure) {
  MaxRangeResult r;
  r.end = MaxRangeResult::End::kStop;
  r.end_goal = 13.2;
  r.end_goal_reached = true;
  EXPECT_EQ(search_end_text(r),
            "search stopped at --stop 13.2 m, which was reached: the largest reachable goal may be larger (raise --stop)");
  r.end_goal_reached = false;
  EXPECT_EQ(search_end_text(r), "search stopped at --stop 13.2 m");
  r.end = MaxRangeResult::End::kNotReached;
  r.end_goal = 13.3;
  EXPECT_EQ(search_end_text(r), "search ended at goal 13.3 m, reached neither cold nor warm");
}

// cmake/VersionInfo.cmake run as the build runs it: the commit of a git checkout, "unknown" for a tree
// without .git (a tarball).
std::string version_of(const fs::path& source, const fs::path& out) {
  const std::string cmd = "cmake -DSOURCE_DIR='" + source.string() + "' -DVERSION=9.8.7 -DOUT='" + out.string() +
                          "' -P '" + THROWBENCH_SOURCE_DIR + "/cmake/VersionInfo.cmake' > /dev/null 2>&1";
  if (std::system(cmd.c_str()) != 0) return "cmake failed";
  std::ifstream in(out);
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string text = ss.str();
  std::smatch m;
  if (!std::regex_search(text, m, std::regex(R"re(return "([^"]*)";)re"))) return "no text";
  return m[1].str();
}

TEST(CliVersion, CommitTakenAtBuildTimeOrUnknown) {
  const fs::path d = fs::temp_directory_path() / ("tb_test_cli_version_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d / "tarball");
  EXPECT_EQ(version_of(d / "tarball", d / "v1.cpp"), "throwbench 9.8.7 (commit unknown)");
  // A checkout of its own (git is a dependency, scripts/deps.sh): its exact commit, "+changes" once a
  // tracked file differs from it, and an untracked file does not count.
  const fs::path repo = d / "checkout";
  fs::create_directories(repo);
  std::ofstream(repo / "a.txt") << "one\n";
  const std::string git = "git -C '" + repo.string() + "' ";
  ASSERT_EQ(std::system((git + "init -q && " + git + "add a.txt && " + git +
                         "-c user.name=t -c user.email=t@t commit -q -m one > /dev/null 2>&1").c_str()),
            0);
  const fs::path head_file = d / "head.txt";
  ASSERT_EQ(std::system((git + "rev-parse HEAD > '" + head_file.string() + "'").c_str()), 0);
  std::string head;
  std::ifstream(head_file) >> head;
  ASSERT_TRUE(std::regex_match(head, std::regex("[0-9a-f]{40}"))) << head;
  std::ofstream(repo / "untracked.txt") << "x\n";
  EXPECT_EQ(version_of(repo, d / "v2.cpp"), "throwbench 9.8.7 (commit " + head + ")");
  std::ofstream(repo / "a.txt") << "two\n";
  EXPECT_EQ(version_of(repo, d / "v3.cpp"), "throwbench 9.8.7 (commit " + head + "+changes)");
  fs::remove_all(d);
}

}  // namespace tb::test_cli_list
