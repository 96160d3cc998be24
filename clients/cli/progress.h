// A progress bar for training jobs on stderr: redrawn in place on a terminal,
// one line per stage change or tenth of progress otherwise (logs, CI).
#pragma once

#include <cstdio>
#include <string>

#include "percept/v1/perception.pb.h"

namespace percept::cli {

class ProgressBar {
 public:
  explicit ProgressBar(std::FILE* out = stderr);
  void Update(const v1::Job& job);
  void Finish();  // Ends the line on a terminal.

 private:
  std::FILE* out_;
  bool terminal_;
  std::string last_stage_;
  int last_tenth_ = -1;
  bool drawn_ = false;
};

}  // namespace percept::cli
