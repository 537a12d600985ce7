// A binary under test as a child process (test_fly, test_sweep): stdout and stderr to files in a
// folder, an optional file-size limit, environment variables removed, the exit code or signal.
#pragma once

#include <fcntl.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace smcmpc::test {

/// What a finished child left.
struct ChildResult {
  int exit_code = -1;  ///< -1 if it did not exit normally
  int term_signal = 0;
  std::string out, err;
};

/// How to start it.
struct ChildLaunch {
  std::string exe;
  std::vector<std::string> args;
  rlim_t file_size_limit = RLIM_INFINITY;  ///< RLIMIT_FSIZE for the child [bytes]
  std::vector<std::string> unset_env;      ///< removed from the child's environment
};

inline std::string slurp_file(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

/// Starts the child with stdout/stderr to `dir`/stdout.txt and stderr.txt; returns its pid.
inline pid_t start_child(const ChildLaunch& l, const std::filesystem::path& dir) {
  const std::string out = (dir / "stdout.txt").string(), err = (dir / "stderr.txt").string();
  const pid_t pid = fork();
  if (pid == 0) {
    const int fo = open(out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    const int fe = open(err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (fo < 0 || fe < 0) _exit(127);
    dup2(fo, 1);
    dup2(fe, 2);
    if (l.file_size_limit != RLIM_INFINITY) {
      const rlimit lim{l.file_size_limit, l.file_size_limit};
      setrlimit(RLIMIT_FSIZE, &lim);
      signal(SIGXFSZ, SIG_IGN);  // writes past the limit fail with EFBIG instead of killing
    }
    for (const std::string& v : l.unset_env) unsetenv(v.c_str());
    std::string exe = l.exe;
    std::vector<std::string> args = l.args;
    std::vector<char*> argv = {exe.data()};
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    execv(exe.c_str(), argv.data());
    _exit(127);
  }
  return pid;
}

/// Waits for it and reads what it wrote.
inline ChildResult finish_child(pid_t pid, const std::filesystem::path& dir) {
  ChildResult p;
  int status = 0;
  waitpid(pid, &status, 0);
  if (WIFEXITED(status)) p.exit_code = WEXITSTATUS(status);
  if (WIFSIGNALED(status)) p.term_signal = WTERMSIG(status);
  p.out = slurp_file(dir / "stdout.txt");
  p.err = slurp_file(dir / "stderr.txt");
  return p;
}

}  // namespace smcmpc::test
