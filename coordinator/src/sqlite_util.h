#pragma once
// Minimal RAII over the SQLite C API: a statement that resets itself, and
// errors that name the database and the statement.
#include <sqlite3.h>

#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

namespace trajlut::coordinator {

class Statement {
 public:
  // persistent: the statement is kept for the connection's lifetime (a
  // cached hot-path statement), so SQLite allocates it outside its lookaside.
  Statement(sqlite3* db, const char* sql, bool persistent = false);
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

  std::int64_t int64(int col) const;
  double real(int col) const;
  std::string text(int col) const;
  bool is_null(int col) const;

 private:
  sqlite3* db_;
  sqlite3_stmt* stmt_ = nullptr;
  std::string sql_;
};

void exec(sqlite3* db, const char* sql);

// JSON number arrays as stored in the schema: "[1.5,2,...]", each number the
// shortest decimal that parses back to the same double (std::to_chars).
std::string to_json_array(const double* values, std::size_t n);
// Throws std::runtime_error for anything but a flat array of numbers.
std::vector<double> parse_json_array(const std::string& json);

}  // namespace trajlut::coordinator
