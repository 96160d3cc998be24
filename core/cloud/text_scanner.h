// Internal to core/cloud: a fast line and number scanner over a whole text
// file held in memory, for the line-oriented formats (Oakland, 3DTK).
#pragma once

#include <charconv>
#include <string>
#include <string_view>

#include "absl/status/statusor.h"

namespace percept::cloud::internal {

// The whole file; NOT_FOUND naming the path when it cannot be opened.
absl::StatusOr<std::string> ReadFileText(const std::string& path);

class TextScanner {
 public:
  explicit TextScanner(std::string_view text) : rest_(text) {}

  // Moves to the next line that is neither blank nor a '#' comment; false
  // at the end of the text.
  bool NextLine() {
    while (!rest_.empty()) {
      const size_t end = rest_.find('\n');
      line_ = rest_.substr(0, end);
      rest_ = end == std::string_view::npos ? std::string_view() : rest_.substr(end + 1);
      ++line_number_;
      SkipSpace();
      if (!line_.empty() && line_.front() != '#') return true;
    }
    return false;
  }

  // Reads the next number of the current line.
  template <typename T>
  bool Next(T& value) {
    SkipSpace();
    const auto [end, error] = std::from_chars(line_.data(), line_.data() + line_.size(), value);
    if (error != std::errc()) return false;
    line_.remove_prefix(end - line_.data());
    return line_.empty() || IsSpace(line_.front());
  }

  // True when only blanks remain on the current line.
  bool AtLineEnd() {
    SkipSpace();
    return line_.empty();
  }

  int line_number() const { return line_number_; }

 private:
  static bool IsSpace(char c) { return c == ' ' || c == '\t' || c == '\r'; }
  void SkipSpace() {
    while (!line_.empty() && IsSpace(line_.front())) line_.remove_prefix(1);
  }

  std::string_view rest_;
  std::string_view line_;
  int line_number_ = 0;
};

}  // namespace percept::cloud::internal
