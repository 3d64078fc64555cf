#include "sqlite_util.h"

#include <cerrno>
#include <charconv>
#include <cstdio>
#include <cstdlib>

namespace trajlut::coordinator {

namespace {
[[noreturn]] void fail(sqlite3* db, const std::string& what, const std::string& sql) {
  throw std::runtime_error("sqlite: " + what + ": " + sqlite3_errmsg(db) + " (in: " + sql + ")");
}
}  // namespace

Statement::Statement(sqlite3* db, const char* sql, bool persistent) : db_(db), sql_(sql) {
  if (sqlite3_prepare_v3(db, sql, -1, persistent ? SQLITE_PREPARE_PERSISTENT : 0, &stmt_,
                         nullptr) != SQLITE_OK) {
    fail(db_, "prepare", sql_);
  }
}

Statement::~Statement() { sqlite3_finalize(stmt_); }

Statement& Statement::bind(int i, std::int64_t v) {
  if (sqlite3_bind_int64(stmt_, i, v) != SQLITE_OK) fail(db_, "bind", sql_);
  return *this;
}
Statement& Statement::bind(int i, double v) {
  if (sqlite3_bind_double(stmt_, i, v) != SQLITE_OK) fail(db_, "bind", sql_);
  return *this;
}
Statement& Statement::bind(int i, const std::string& v) {
  if (sqlite3_bind_text(stmt_, i, v.data(), static_cast<int>(v.size()), SQLITE_TRANSIENT) !=
      SQLITE_OK) {
    fail(db_, "bind", sql_);
  }
  return *this;
}
Statement& Statement::bind_blob(int i, const std::string& bytes) {
  if (sqlite3_bind_blob(stmt_, i, bytes.data(), static_cast<int>(bytes.size()),
                        SQLITE_TRANSIENT) != SQLITE_OK) {
    fail(db_, "bind", sql_);
  }
  return *this;
}
Statement& Statement::bind_null(int i) {
  if (sqlite3_bind_null(stmt_, i) != SQLITE_OK) fail(db_, "bind", sql_);
  return *this;
}

bool Statement::step() {
  const int rc = sqlite3_step(stmt_);
  if (rc == SQLITE_ROW) return true;
  if (rc == SQLITE_DONE) return false;
  const std::string msg = sqlite3_errmsg(db_);
  sqlite3_reset(stmt_);
  throw std::runtime_error("sqlite: step: " + msg + " (in: " + sql_ + ")");
}

int Statement::run() {
  while (step()) {
  }
  const int changes = sqlite3_changes(db_);
  reset();
  return changes;
}

void Statement::reset() {
  sqlite3_reset(stmt_);
  sqlite3_clear_bindings(stmt_);
}

std::int64_t Statement::int64(int col) const { return sqlite3_column_int64(stmt_, col); }
double Statement::real(int col) const { return sqlite3_column_double(stmt_, col); }
std::string Statement::text(int col) const {
  const auto* p = sqlite3_column_blob(stmt_, col);
  const int n = sqlite3_column_bytes(stmt_, col);
  return p ? std::string(static_cast<const char*>(p), static_cast<std::size_t>(n)) : std::string();
}
bool Statement::is_null(int col) const { return sqlite3_column_type(stmt_, col) == SQLITE_NULL; }

void exec(sqlite3* db, const char* sql) {
  char* err = nullptr;
  if (sqlite3_exec(db, sql, nullptr, nullptr, &err) != SQLITE_OK) {
    const std::string msg = err ? err : "unknown error";
    sqlite3_free(err);
    throw std::runtime_error("sqlite: " + msg + " (in: " + std::string(sql).substr(0, 80) + ")");
  }
}

std::string to_json_array(const double* values, std::size_t n) {
  std::string out;
  // 24 bytes is the longest shortest-round-trip double ("-2.2250738585072014e-308"), plus ','.
  out.reserve(2 + n * 25);
  out += '[';
  char buf[32];
  for (std::size_t i = 0; i < n; ++i) {
    // Shortest representation that round-trips exactly (a third the cost of
    // snprintf("%.17g") on the result path, and shorter text).
    const std::to_chars_result r = std::to_chars(buf, buf + sizeof buf, values[i]);
    if (i) out += ',';
    out.append(buf, r.ptr);
  }
  out += ']';
  return out;
}

std::vector<double> parse_json_array(const std::string& json) {
  std::vector<double> out;
  const char* p = json.c_str();
  const auto skip = [&p] {
    while (*p == ' ' || *p == '\n' || *p == '\t' || *p == '\r') ++p;
  };
  skip();
  if (*p++ != '[') throw std::runtime_error("JSON array expected: " + json.substr(0, 40));
  skip();
  if (*p == ']') return out;
  while (true) {
    skip();
    char* end = nullptr;
    errno = 0;
    const double v = std::strtod(p, &end);
    if (end == p || errno == ERANGE) {
      throw std::runtime_error("JSON number expected: " + json.substr(0, 40));
    }
    out.push_back(v);
    p = end;
    skip();
    if (*p == ',') {
      ++p;
      continue;
    }
    if (*p == ']') break;
    throw std::runtime_error("malformed JSON array: " + json.substr(0, 40));
  }
  return out;
}

}  // namespace trajlut::coordinator
