#pragma once
// One writer per table: an exclusive flock(2) on the database file itself, taken by the
// coordinator's Store before SQLite opens the file, held until after SQLite has closed it.
// flock locks are independent of the POSIX byte-range locks SQLite takes, so readers
// (trajlut query/export, sqlite3) are unaffected; a second coordinator or `trajlut run`
// meets the lock before it reads, writes or rewrites anything.

#include <string>

namespace trajlut::store {

class WriterLock {
 public:
  // Creates the file if missing (an empty file is a new SQLite database).  Throws
  // std::runtime_error naming the file, and the holder's pid where the kernel reports it,
  // if another process holds the lock or the file cannot be opened for writing.
  explicit WriterLock(const std::string& path);
  ~WriterLock();
  WriterLock(const WriterLock&) = delete;
  WriterLock& operator=(const WriterLock&) = delete;

 private:
  int fd_ = -1;
};

}  // namespace trajlut::store
