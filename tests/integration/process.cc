#include "tests/integration/process.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <fstream>
#include <regex>
#include <sstream>
#include <thread>

extern char** environ;

namespace percept::testing {
namespace {

using Clock = std::chrono::steady_clock;

Clock::time_point Deadline(double seconds) {
  return Clock::now() + std::chrono::milliseconds(static_cast<int64_t>(seconds * 1000));
}

std::vector<char*> Pointers(std::vector<std::string>& strings) {
  std::vector<char*> out;
  for (auto& s : strings) out.push_back(s.data());
  out.push_back(nullptr);
  return out;
}

// Forks and execs argv with stdout and stderr sent to the given files (the
// same path for both appends them to one file). Only async-signal-safe calls
// run between fork and exec.
pid_t Spawn(std::vector<std::string> argv, const std::vector<std::string>& extra_env,
            const std::string& out_path, const std::string& err_path) {
  std::vector<std::string> env;
  for (char** e = environ; *e; ++e) env.emplace_back(*e);
  env.insert(env.end(), extra_env.begin(), extra_env.end());
  std::vector<char*> args = Pointers(argv), envp = Pointers(env);
  const pid_t parent = getpid();
  const pid_t pid = fork();
  if (pid != 0) return pid;
  prctl(PR_SET_PDEATHSIG, SIGKILL);
  if (getppid() != parent) _exit(127);
  const int out = open(out_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  const int err =
      err_path == out_path ? out : open(err_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  if (out < 0 || err < 0 || dup2(out, 1) < 0 || dup2(err, 2) < 0) _exit(127);
  const int null = open("/dev/null", O_RDONLY);
  if (null >= 0) dup2(null, 0);
  execve(args[0], args.data(), envp.data());
  _exit(127);
}

// Waits for `pid` until `deadline`; true with *status when it exited.
bool WaitUntil(pid_t pid, Clock::time_point deadline, int* status) {
  while (true) {
    const pid_t done = waitpid(pid, status, WNOHANG);
    if (done == pid) return true;
    if (done < 0 || Clock::now() >= deadline) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
}

void Kill(pid_t pid) {
  int status = 0;
  kill(pid, SIGKILL);
  waitpid(pid, &status, 0);
}

}  // namespace

std::string ReadFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream buffer;
  buffer << in.rdbuf();
  return buffer.str();
}

std::string MakeTempDir(const std::string& prefix) {
  const char* tmp = std::getenv("TMPDIR");
  std::string pattern = std::string(tmp && *tmp ? tmp : "/tmp") + "/" + prefix + "XXXXXX";
  if (!mkdtemp(pattern.data())) return "";
  return pattern;
}

RunResult Run(const std::vector<std::string>& argv, double timeout_s, const std::string& scratch,
              const std::vector<std::string>& extra_env) {
  static int counter = 0;
  const std::string stem = scratch + "/run" + std::to_string(counter++);
  const pid_t pid = Spawn(argv, extra_env, stem + ".out", stem + ".err");
  RunResult result;
  int status = 0;
  if (pid < 0) return result;
  if (!WaitUntil(pid, Deadline(timeout_s), &status)) {
    Kill(pid);
    result.timed_out = true;
  } else if (WIFEXITED(status)) {
    result.exit_code = WEXITSTATUS(status);
  }
  result.out = ReadFile(stem + ".out");
  result.err = ReadFile(stem + ".err");
  return result;
}

std::unique_ptr<Perceptd> Perceptd::Start(const std::string& binary, const std::string& store,
                                          const std::vector<std::string>& flags,
                                          const std::string& log_path, double timeout_s,
                                          std::string* error) {
  std::vector<std::string> argv = {binary, "--listen", "127.0.0.1:0", "--model-store", store};
  argv.insert(argv.end(), flags.begin(), flags.end());
  const pid_t pid = Spawn(argv, {}, log_path, log_path);
  if (pid < 0) {
    *error = "fork failed";
    return nullptr;
  }
  std::unique_ptr<Perceptd> server(new Perceptd(pid, log_path));
  const std::regex listening("perceptd listening on (\\S+)");
  const auto deadline = Deadline(timeout_s);
  while (Clock::now() < deadline) {
    std::smatch match;
    const std::string log = server->Log();
    if (std::regex_search(log, match, listening)) {
      server->address_ = match[1];
      return server;
    }
    int status = 0;
    if (waitpid(pid, &status, WNOHANG) == pid) {
      server->pid_ = -1;
      *error = "perceptd exited before listening:\n" + server->Log();
      return nullptr;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  *error = "perceptd did not print its address in time:\n" + server->Log();
  return nullptr;
}

Perceptd::~Perceptd() {
  if (pid_ > 0) Kill(pid_);
}

std::string Perceptd::Log() const { return ReadFile(log_path_); }

bool Perceptd::Stop(double timeout_s) {
  if (pid_ <= 0) return false;
  kill(pid_, SIGTERM);
  int status = 0;
  const bool exited = WaitUntil(pid_, Deadline(timeout_s), &status);
  if (!exited) Kill(pid_);
  pid_ = -1;
  return exited && WIFEXITED(status) && WEXITSTATUS(status) == 0;
}

}  // namespace percept::testing
