#pragma once
// The one RAII wrapper over the SQLite C API that every reader and writer of a
// table uses: a connection, a statement that resets itself, and errors that
// carry SQLite's result code and name the statement.
#include <sqlite3.h>

#include <cstdint>
#include <stdexcept>
#include <string>

namespace trajlut::store {

class SqliteError : public std::runtime_error {
 public:
  // what(): "sqlite: <stage>: <message> (in: <sql>)"; message(): SQLite's own text.
  SqliteError(int code, const std::string& stage, const std::string& message, const std::string& sql);
  int code() const { return code_; }  // SQLITE_NOTADB, SQLITE_BUSY, ...
  const std::string& message() const { return message_; }

 private:
  int code_;
  std::string message_;
};

class Database {
 public:
  // flags: SQLITE_OPEN_READONLY, or SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE.  Waits up
  // to busy_timeout_ms for another connection's lock.  Throws SqliteError (stage "open").
  Database(const std::string& path, int flags, int busy_timeout_ms = 5000);
  ~Database();
  Database(const Database&) = delete;
  Database& operator=(const Database&) = delete;
  Database(Database&& other) noexcept;
  Database& operator=(Database&& other) noexcept;

  sqlite3* get() const { return db_; }
  // Runs one or more statements without results.
  void exec(const std::string& sql) const;

 private:
  sqlite3* db_ = nullptr;
};

class Statement {
 public:
  // persistent: the statement is kept for the connection's lifetime (a
  // cached hot-path statement), so SQLite allocates it outside its lookaside.
  Statement(sqlite3* db, const char* sql, bool persistent = false);
  Statement(const Database& db, const std::string& sql) : Statement(db.get(), sql.c_str()) {}
  ~Statement();
  Statement(const Statement&) = delete;
  Statement& operator=(const Statement&) = delete;

  Statement& bind(int i, std::int64_t v);
  Statement& bind(int i, int v) { return bind(i, static_cast<std::int64_t>(v)); }
  Statement& bind(int i, double v);
  Statement& bind(int i, const std::string& v);
  Statement& bind_blob(int i, const std::string& bytes);
  Statement& bind_null(int i);
  // True while a row is available.
  bool step();
  // Steps to completion (for INSERT/UPDATE); returns sqlite3_changes().
  int run();
  void reset();

  int columns() const;
  std::int64_t int64(int col) const;
  int int32(int col) const { return static_cast<int>(int64(col)); }
  double real(int col) const;
  double real_or(int col, double if_null) const { return is_null(col) ? if_null : real(col); }
  // TEXT or BLOB bytes ("" for NULL).
  std::string text(int col) const;
  bool is_null(int col) const;

 private:
  sqlite3* db_;
  sqlite3_stmt* stmt_ = nullptr;
  std::string sql_;
};

void exec(sqlite3* db, const char* sql);

}  // namespace trajlut::store
