// Resident memory of a process, from /proc/PID/status (Linux).
#pragma once

#include <sys/types.h>

#include <cstdlib>
#include <fstream>
#include <string>

namespace percept::bench {

// kB of a line such as "VmRSS:" (resident now) or "VmHWM:" (peak
// resident); -1 when the process or the line is missing.
inline long StatusKb(pid_t pid, const std::string& key) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/status");
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind(key, 0) == 0) return std::atol(line.c_str() + key.size());
  }
  return -1;
}

}  // namespace percept::bench
