#include "clients/cli/progress.h"

#include <unistd.h>

#include <algorithm>

namespace percept::cli {

ProgressBar::ProgressBar(std::FILE* out) : out_(out), terminal_(isatty(fileno(out))) {}

void ProgressBar::Update(const v1::Job& job) {
  constexpr int kWidth = 30;
  const double fraction = std::clamp(job.fraction(), 0.0, 1.0);
  const int tenth = static_cast<int>(fraction * 10);
  if (!terminal_ && job.stage() == last_stage_ && tenth == last_tenth_) return;
  last_stage_ = job.stage();
  last_tenth_ = tenth;
  const int filled = static_cast<int>(fraction * kWidth);
  const std::string bar = std::string(filled, '#') + std::string(kWidth - filled, '.');
  std::fprintf(out_, "%s[%s] %3.0f%% %-10s %s%s", terminal_ ? "\r\033[K" : "", bar.c_str(),
               100 * fraction, job.stage().c_str(), job.message().c_str(), terminal_ ? "" : "\n");
  std::fflush(out_);
  drawn_ = true;
}

void ProgressBar::Finish() {
  if (terminal_ && drawn_) std::fputc('\n', out_);
  drawn_ = false;
}

}  // namespace percept::cli
