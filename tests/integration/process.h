// Child processes for the integration tests: commands run to completion
// under a time limit, and perceptd kept running in the background. Children
// are killed if the test process dies (PR_SET_PDEATHSIG), so a crashed or
// timed-out test never leaves a server behind.
#pragma once

#include <sys/types.h>

#include <memory>
#include <string>
#include <vector>

namespace percept::testing {

struct RunResult {
  int exit_code = -1;  // -1 when killed by a signal or the time limit.
  bool timed_out = false;
  std::string out, err;
};

// Runs argv[0] (a path) with `extra_env` ("KEY=VALUE") added to this
// process's environment; kills it after `timeout_s`. `scratch` is a directory
// for its captured output.
RunResult Run(const std::vector<std::string>& argv, double timeout_s, const std::string& scratch,
              const std::vector<std::string>& extra_env = {});

// A perceptd on 127.0.0.1:0, its stdout and stderr in `log_path`.
class Perceptd {
 public:
  // Runs `binary --listen 127.0.0.1:0 --model-store store flags...`; waits up
  // to `timeout_s` for "perceptd listening on HOST:PORT". nullptr (with the
  // reason in *error) when it exits or stays silent.
  static std::unique_ptr<Perceptd> Start(const std::string& binary, const std::string& store,
                                         const std::vector<std::string>& flags,
                                         const std::string& log_path, double timeout_s,
                                         std::string* error);
  ~Perceptd();  // Kills the server if it still runs.

  const std::string& address() const { return address_; }
  pid_t pid() const { return pid_; }
  std::string Log() const;
  // SIGTERM, then SIGKILL after `timeout_s`; true when it exited with 0.
  bool Stop(double timeout_s);

 private:
  Perceptd(pid_t pid, std::string log_path) : pid_(pid), log_path_(std::move(log_path)) {}
  pid_t pid_;
  std::string log_path_;
  std::string address_;
};

// A fresh directory under $TMPDIR (or /tmp), removed by the caller.
std::string MakeTempDir(const std::string& prefix);
std::string ReadFile(const std::string& path);

}  // namespace percept::testing
