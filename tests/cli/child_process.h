#pragma once
// Runs the real `trajlut` binary as a child process (no shell), capturing exit code,
// stdout and stderr: the CLI tests exercise exactly what a user runs.
#include <errno.h>
#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace trajlut::test {

struct ChildResult {
  int exit_code = -1;  // 128 + signal when killed by a signal
  std::string out;
  std::string err;
};

inline std::string read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// Starts argv (argv[0] is the program path) with stdout/stderr going to files in
// scratch_dir; returns its pid.  finish_child() waits for it and reads the output back.
inline pid_t start_child(const std::vector<std::string>& argv, const std::string& scratch_dir,
                         const std::string& cwd = "") {
  const std::string out_path = scratch_dir + "/child.stdout";
  const std::string err_path = scratch_dir + "/child.stderr";
  const pid_t pid = ::fork();
  if (pid < 0) throw std::runtime_error("fork failed");
  if (pid == 0) {
    const int out = ::open(out_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    const int err = ::open(err_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    const int in = ::open("/dev/null", O_RDONLY);
    if (out < 0 || err < 0 || in < 0) ::_exit(126);
    ::dup2(in, 0);
    ::dup2(out, 1);
    ::dup2(err, 2);
    if (!cwd.empty() && ::chdir(cwd.c_str()) != 0) ::_exit(126);
    std::vector<char*> args;
    for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
    args.push_back(nullptr);
    ::execv(args[0], args.data());
    ::_exit(127);
  }
  return pid;
}

inline ChildResult finish_child(pid_t pid, const std::string& scratch_dir) {
  const std::string out_path = scratch_dir + "/child.stdout";
  const std::string err_path = scratch_dir + "/child.stderr";
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) throw std::runtime_error("waitpid failed");
  }
  ChildResult r;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  r.out = read_file(out_path);
  r.err = read_file(err_path);
  return r;
}

inline ChildResult run_child(const std::vector<std::string>& argv, const std::string& scratch_dir,
                             const std::string& cwd = "") {
  return finish_child(start_child(argv, scratch_dir, cwd), scratch_dir);
}

}  // namespace trajlut::test
