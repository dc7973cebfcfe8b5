// One writer per results folder: an advisory lock (flock) on a file in the folder, held for as long as a
// suite writes into it, so that two suites cannot interleave, duplicate or lose rows of one runs.csv.
#pragma once

#include <string>

namespace tb {

/// Holds an exclusive flock(2) on <dir>/suite.lock for its lifetime, with the holder's PID written in the
/// file. The kernel drops the lock when the holder's process (and every child it forked) has ended, so a
/// lock left by a process that died is simply taken over; the file itself stays (removing it would let a
/// third process lock a fresh file while a second still holds the old one).
class FolderLock {
 public:
  /// Takes the lock; `dir` must exist. Throws std::invalid_argument("<where>: <dir> is in use by another
  /// suite (pid N) ...") when another process holds it, std::runtime_error naming the file and the OS's
  /// reason when it cannot be opened.
  FolderLock(const std::string& dir, const std::string& where);
  ~FolderLock();
  FolderLock(const FolderLock&) = delete;
  FolderLock& operator=(const FolderLock&) = delete;

  const std::string& path() const { return path_; }

 private:
  int fd_ = -1;
  std::string path_;
};

}  // namespace tb
