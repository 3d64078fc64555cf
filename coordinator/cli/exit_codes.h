#pragma once
// Exit codes of the `trajlut` command line tool (documented in docs/cli.md, "Exit codes",
// and printed by `trajlut --help`).  Scripts may rely on them: they are part of the CLI's
// stable interface.
#include <stdexcept>
#include <string>

namespace trajlut::cli {

enum class Exit : int {
  kOk = 0,            // success (a cell that did not converge is a stored result, not an error)
  kRuntime = 1,       // unexpected runtime failure (I/O error, solver backend unavailable, ...)
  kUsage = 2,         // bad invocation or bad input: unknown subcommand/option, bad YAML,
                      // wrong field type, unknown axis, value out of range
  kNotFound = 3,      // a named thing does not exist: file, database, job, cell
  kBadDatabase = 4,   // the file is not a trajlut database, or has another schema version
  kUnavailable = 5,   // the coordinator cannot be reached / did not answer in time
  kInterrupted = 130  // stopped by SIGINT/SIGTERM; `trajlut run` resumes when re-run
};

// Help text for the exit codes, shared by `trajlut --help` and docs/cli.md.
inline const char* exit_codes_help() {
  return "Exit codes:\n"
         "  0    success\n"
         "  1    runtime failure (I/O error, solver backend unavailable, ...)\n"
         "  2    bad invocation or bad input (unknown subcommand or option, bad YAML,\n"
         "       wrong field type, unknown axis, value out of range)\n"
         "  3    not found (scenario or job file, database, job, cell)\n"
         "  4    not a trajlut database, or a different schema version\n"
         "  5    coordinator unreachable or not answering\n"
         "  130  interrupted (SIGINT/SIGTERM); re-run `trajlut run` to resume\n";
}

// Thrown by the subcommands; main() prints "trajlut: error: <what>" and exits with code().
class CliError : public std::runtime_error {
 public:
  CliError(Exit code, const std::string& message) : std::runtime_error(message), code_(code) {}
  Exit code() const { return code_; }

 private:
  Exit code_;
};

}  // namespace trajlut::cli
