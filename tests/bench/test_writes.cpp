// Every write checked (bench/lib/csv.hpp): a file that cannot be written whole is never put in place, and the
// error names the file and the OS's reason. A full disk is simulated by a file-size limit (RLIMIT_FSIZE) in a
// forked child; a missing folder and a read-only file system by paths that give ENOENT and EROFS/EACCES.
#include <gtest/gtest.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <csignal>
#include <functional>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>

#include "bench/lib/csv.hpp"

namespace tb {
namespace test_writes {
namespace fs = std::filesystem;

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "";
}

std::string read_text(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

TEST(Writes, AMissingFolderIsNamedWithTheReason) {
  EXPECT_EQ(error_of([] { write_text_atomic("/nonexistent-tb-folder/summary.json", "{}"); }),
            "/nonexistent-tb-folder/summary.json.tmp: cannot open for writing: No such file or directory");
  EXPECT_EQ(error_of([] { CsvAppender a("/nonexistent-tb-folder/runs.csv", {"a"}); }),
            "/nonexistent-tb-folder/runs.csv: cannot open for writing: No such file or directory");
  // /proc is read-only for new files, whoever runs the test.
  const std::string proc = error_of([] { write_text_atomic("/proc/tb-summary.json", "{}"); });
  EXPECT_EQ(proc.rfind("/proc/tb-summary.json.tmp: cannot open for writing: ", 0), 0u) << proc;
}

// In a child with a 64-byte file-size limit: a whole-file write beyond it fails and leaves the old file;
// an appended row beyond it fails naming the file. The child reports through its exit code.
TEST(Writes, AFullDiskLeavesTheOldFileAndSaysSo) {
  const fs::path d = fs::temp_directory_path() / ("tb_test_writes_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  const std::string path = (d / "summary.json").string(), csv = (d / "runs.csv").string();
  write_text_atomic(path, "old");
  const pid_t pid = ::fork();
  if (pid == 0) {
    std::signal(SIGXFSZ, SIG_IGN);  // EFBIG instead of the signal
    const rlimit lim{64, 64};
    ::setrlimit(RLIMIT_FSIZE, &lim);
    int code = 0;
    const std::string e1 = error_of([&] { write_text_atomic(path, std::string(1000, 'x')); });
    if (e1 != path + ".tmp: cannot write: File too large") code |= 1;
    const std::string e2 = error_of([&] {
      CsvAppender a(csv, {"run_id", "status"});
      a.append({std::string(100, 'r'), "success"});
    });
    if (e2 != csv + ": cannot write: File too large") code |= 2;
    std::_Exit(code);
  }
  int status = 0;
  ASSERT_EQ(::waitpid(pid, &status, 0), pid);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 0) << "1: the whole-file write, 2: the appended row";
  EXPECT_EQ(read_text(path), "old");  // never replaced by a part
  EXPECT_FALSE(fs::exists(path + ".tmp"));
  fs::remove_all(d);
}

}  // namespace test_writes
}  // namespace tb
