#include "trajlut/store/writer_lock.h"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <sys/sysmacros.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace trajlut::store {

namespace {

// The pid holding an flock on (dev, ino), from /proc/locks; 0 if not found.
// Line format: "1: FLOCK  ADVISORY  WRITE 4242 fd:01:131090 0 EOF" (major:minor in hex).
long flock_holder(const struct stat& st) {
  std::ifstream locks("/proc/locks");
  std::string line;
  while (std::getline(locks, line)) {
    std::istringstream in(line);
    std::string id, kind, mode, access, device;
    long pid = 0;
    if (!(in >> id >> kind >> mode >> access >> pid >> device) || kind != "FLOCK") continue;
    unsigned major_dev = 0, minor_dev = 0;
    unsigned long long inode = 0;
    if (std::sscanf(device.c_str(), "%x:%x:%llu", &major_dev, &minor_dev, &inode) != 3) continue;
    if (major_dev == major(st.st_dev) && minor_dev == minor(st.st_dev) && inode == st.st_ino) {
      return pid;
    }
  }
  return 0;
}

}  // namespace

WriterLock::WriterLock(const std::string& path) {
  if (path.empty()) throw std::runtime_error("store: no database path given (--db)");
  fd_ = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd_ < 0) {
    throw std::runtime_error("cannot open database '" + path + "' for writing: " +
                             std::strerror(errno));
  }
  if (::flock(fd_, LOCK_EX | LOCK_NB) == 0) return;
  const int err = errno;
  struct stat st {};
  const long holder = (err == EWOULDBLOCK && ::fstat(fd_, &st) == 0) ? flock_holder(st) : 0;
  ::close(fd_);
  if (err != EWOULDBLOCK) {
    throw std::runtime_error("cannot lock database '" + path + "': " + std::strerror(err));
  }
  throw std::runtime_error("database '" + path + "' is in use by another coordinator" +
                           (holder > 0 ? " (pid " + std::to_string(holder) + ")" : "") +
                           "; one coordinator per table");
}

WriterLock::~WriterLock() { ::close(fd_); }

}  // namespace trajlut::store
