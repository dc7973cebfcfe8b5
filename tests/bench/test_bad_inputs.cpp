// The folder of malformed and extreme inputs (tests/fixtures/bad/cases.toml): each command line is refused
// before any work starts, with its exit status and one line naming the option, file or key, and leaves its
// output folder as it was: without results, or with the earlier ones a case put there (`existing`) untouched.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <string>
#include <toml++/toml.h>
#include <vector>

#include "bench/cli/commands.hpp"

namespace test_bad_inputs {
namespace fs = std::filesystem;

const fs::path kDir = fs::path(THROWBENCH_SOURCE_DIR) / "tests/fixtures/bad";

std::string substitute(std::string s, const std::string& key, const std::string& value) {
  for (size_t at = s.find(key); at != std::string::npos; at = s.find(key, at + value.size()))
    s.replace(at, key.size(), value);
  return s;
}

int run_command(const std::vector<std::string>& argv) {
  const std::string& cmd = argv.at(0);
  const std::vector<std::string> args(argv.begin() + 1, argv.end());
  if (cmd == "model") return tb::cli::run_model(args);
  if (cmd == "solve") return tb::cli::run_solve(args);
  if (cmd == "suite") return tb::cli::run_suite(args);
  if (cmd == "max-range") return tb::cli::run_max_range(args);
  if (cmd == "execute") return tb::cli::run_execute(args);
  ADD_FAILURE() << "unknown command " << cmd;
  return -1;
}

// Files left in a folder, recursively (the refusal must leave none).
std::vector<std::string> files_in(const fs::path& d) {
  std::vector<std::string> out;
  std::error_code ec;
  for (auto it = fs::recursive_directory_iterator(d, ec); !ec && it != fs::recursive_directory_iterator(); ++it)
    if (it->is_regular_file()) out.push_back(it->path().string());
  return out;
}

TEST(BadInputs, EveryCaseIsRefusedNamingItsOptionOrKey) {
  const toml::table cases = toml::parse_file((kDir / "cases.toml").string());
  const toml::array* list = cases["case"].as_array();
  ASSERT_NE(list, nullptr);
  ASSERT_GE(list->size(), 4u);
  const fs::path base = fs::temp_directory_path() / ("tb_test_bad_inputs_" + std::to_string(::getpid()));
  int index = 0;
  for (const toml::node& n : *list) {
    const toml::table& c = *n.as_table();
    const std::string name = c["name"].value_or(std::string());
    SCOPED_TRACE(name);
    const fs::path out = base / std::to_string(index++);
    fs::remove_all(out);
    fs::create_directories(out);
    // Earlier results: each file holds its own name, to be found unchanged.
    std::vector<std::string> earlier;
    if (const toml::array* e = c["existing"].as_array())
      for (const toml::node& f : *e) {
        const fs::path p = out / f.value_or(std::string());
        fs::create_directories(p.parent_path());
        std::ofstream(p) << p.string() << "\n";
        earlier.push_back(p.string());
      }
    std::vector<std::string> argv;
    for (const toml::node& a : *c["args"].as_array())
      argv.push_back(substitute(substitute(a.value_or(std::string()), "{dir}", kDir.string()), "{out}", out.string()));
    testing::internal::CaptureStdout();
    testing::internal::CaptureStderr();
    const int rc = run_command(argv);
    const std::string err = testing::internal::GetCapturedStderr();
    (void)testing::internal::GetCapturedStdout();
    EXPECT_EQ(rc, c["status"].value_or(-1)) << err;
    const std::string message = substitute(c["message"].value_or(std::string("?")), "{out}", out.string());
    EXPECT_NE(err.find(message), std::string::npos) << "stderr: " << err << "\nexpected: " << message;
    EXPECT_LE(std::count(err.begin(), err.end(), '\n'), 1) << err;  // one line
    // No new file (the lock file of a suite that got as far as the folder is its only trace), none changed.
    std::vector<std::string> left = files_in(out);
    std::erase(left, (out / "suite.lock").string());
    std::sort(left.begin(), left.end());
    std::sort(earlier.begin(), earlier.end());
    EXPECT_EQ(left, earlier);
    for (const std::string& f : earlier) {
      std::ifstream in(f);
      std::string text;
      std::getline(in, text);
      EXPECT_EQ(text, f);
    }
  }
  fs::remove_all(base);
}

}  // namespace test_bad_inputs
