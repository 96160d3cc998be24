#include "core/cloud/file_guard.h"

#include <cctype>
#include <cstdint>
#include <fstream>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "absl/strings/escaping.h"
#include "absl/strings/str_cat.h"

namespace percept::cloud::internal {
namespace {

// Header lines are short; a file with no end of header in this many bytes
// is not one we read.
constexpr std::streamoff kMaxHeaderBytes = 1 << 20;
// LZF expands at most ~100x; a header claiming more is corrupt.
constexpr uint64_t kMaxLzfRatio = 256;

absl::Status Bad(const std::string& path, std::string_view format, const std::string& why) {
  return absl::InvalidArgumentError(
      absl::StrCat("cannot read ", std::string(format), " file ", path, ": ", why));
}

std::vector<std::string> Tokens(const std::string& line) {
  std::istringstream in(line);
  std::vector<std::string> tokens;
  for (std::string token; in >> token;) tokens.push_back(token);
  return tokens;
}

bool ToUint(const std::string& text, uint64_t& value) {
  try {
    size_t used = 0;
    value = std::stoull(text, &used);
    return used == text.size() && text[0] != '-';
  } catch (const std::exception&) {
    return false;
  }
}

bool ParseUints(const std::vector<std::string>& tokens, std::vector<uint64_t>& values) {
  values.clear();
  for (size_t i = 1; i < tokens.size(); ++i) {
    if (!ToUint(tokens[i], values.emplace_back())) return false;
  }
  return true;
}

uint64_t Remaining(std::ifstream& in, std::streamoff position) {
  in.clear();
  in.seekg(0, std::ios::end);
  const std::streamoff end = in.tellg();
  return end > position ? static_cast<uint64_t>(end - position) : 0;
}

struct PcdHeader {
  size_t fields = 0;
  std::vector<uint64_t> sizes, counts;
  std::vector<std::string> types;
  uint64_t width = 0, height = 1;
  std::string data;
  std::string unknown_keyword;  // The first header line PCD does not define.
};

bool IsPcdKeyword(const std::string& word) {
  static const std::set<std::string> kKeywords = {"VERSION",   "FIELDS", "COLUMNS", "SIZE",
                                                  "TYPE",      "COUNT",  "WIDTH",   "HEIGHT",
                                                  "VIEWPOINT", "POINTS", "DATA"};
  return kKeywords.count(word) > 0;
}

// Reads header lines up to DATA; returns the offset just past it, or -1.
std::streamoff ReadPcdHeader(std::ifstream& in, PcdHeader& h, bool& numbers_ok) {
  numbers_ok = true;
  for (std::string line; std::getline(in, line);) {
    if (in.tellg() > kMaxHeaderBytes) return -1;
    const std::vector<std::string> t = Tokens(line);
    if (t.empty() || t[0][0] == '#') continue;
    if (!IsPcdKeyword(t[0]) && h.unknown_keyword.empty()) h.unknown_keyword = t[0];
    if (t[0] == "FIELDS") h.fields = t.size() - 1;
    if (t[0] == "SIZE") numbers_ok &= ParseUints(t, h.sizes);
    if (t[0] == "COUNT") numbers_ok &= ParseUints(t, h.counts);
    if (t[0] == "TYPE") h.types.assign(t.begin() + 1, t.end());
    if (t[0] == "WIDTH") numbers_ok &= t.size() == 2 && ToUint(t[1], h.width);
    if (t[0] == "HEIGHT") numbers_ok &= t.size() == 2 && ToUint(t[1], h.height);
    if (t[0] == "DATA") {
      h.data = t.size() == 2 ? t[1] : "";
      return in.tellg();
    }
  }
  return -1;
}

// PCL's PCD reader goes on reading header lines after DATA (skipping
// blank and comment lines) until one does not start with a keyword (it
// compares prefixes), so a body whose first line does is parsed as header
// and crashes it (found by fuzz/). True when the body starts so.
bool BodyReadsAsHeader(std::ifstream& in, std::streamoff body) {
  static const char* const kKeywords[] = {"VERSION",   "FIELDS", "COLUMNS", "SIZE",
                                          "TYPE",      "COUNT",  "WIDTH",   "HEIGHT",
                                          "VIEWPOINT", "POINTS", "DATA"};
  in.clear();
  in.seekg(body);
  for (std::string line; std::getline(in, line);) {
    if (in.tellg() > kMaxHeaderBytes) return false;
    const std::vector<std::string> t = Tokens(line);
    if (t.empty() || t[0][0] == '#') continue;
    for (const char* keyword : kKeywords)
      if (t[0].rfind(keyword, 0) == 0) return true;
    return false;
  }
  return false;
}

// `needed`: the fewest bytes the body can have for the header to be true.
absl::Status CheckPcdBody(const std::string& path, std::ifstream& in, std::streamoff body,
                          uint64_t needed) {
  if (needed > Remaining(in, body)) {
    return Bad(path, "PCD", "header promises more points than the file holds");
  }
  return absl::OkStatus();
}

absl::Status CheckCompressed(const std::string& path, std::ifstream& in, std::streamoff body,
                             uint64_t bytes) {
  if (bytes == 0) return absl::OkStatus();
  const uint64_t remaining = Remaining(in, body);
  uint32_t sizes[2] = {0, 0};
  in.seekg(body);
  if (remaining < sizeof(sizes) || !in.read(reinterpret_cast<char*>(sizes), sizeof(sizes))) {
    return Bad(path, "PCD", "compressed data is missing");
  }
  if (sizes[0] > remaining - sizeof(sizes)) {
    return Bad(path, "PCD", absl::StrCat("compressed size ", sizes[0], " exceeds the file"));
  }
  if (sizes[1] != bytes || bytes > kMaxLzfRatio * (uint64_t{sizes[0]} + 16)) {
    return Bad(path, "PCD",
               absl::StrCat("uncompressed size ", sizes[1], " does not match ", bytes,
                            " bytes of points"));
  }
  return absl::OkStatus();
}

// The TYPE/SIZE pairs PCL's PCD reader can decode (it reads TYPE
// case-insensitively); others crash it.
bool IsPcdFieldType(const std::string& type, uint64_t size) {
  if (type.size() != 1) return false;
  switch (std::toupper(static_cast<unsigned char>(type[0]))) {
    case 'I':
    case 'U':
      return size == 1 || size == 2 || size == 4 || size == 8;
    case 'F':
      return size == 4 || size == 8;
    default:
      return false;
  }
}

uint64_t PlyTypeSize(const std::string& type) {
  if (type == "char" || type == "uchar" || type == "int8" || type == "uint8") return 1;
  if (type == "short" || type == "ushort" || type == "int16" || type == "uint16") return 2;
  if (type == "int" || type == "uint" || type == "float" || type == "int32" || type == "uint32" ||
      type == "float32") {
    return 4;
  }
  if (type == "double" || type == "float64") return 8;
  return 0;
}

}  // namespace

absl::Status CheckPcdHeader(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return absl::NotFoundError(absl::StrCat("cannot open ", path));
  PcdHeader h;
  bool numbers_ok = true;
  const std::streamoff body = ReadPcdHeader(in, h, numbers_ok);
  const auto bad = [&](const std::string& why) { return Bad(path, "PCD", why); };
  if (body < 0) return bad("no DATA line in the header");
  if (!numbers_ok) return bad("malformed SIZE, COUNT, WIDTH or HEIGHT");
  // PCL's reader crashes on some of these (found by fuzz/).
  if (!h.unknown_keyword.empty()) {
    return bad(absl::StrCat("unknown header line '", absl::CHexEscape(h.unknown_keyword), "'"));
  }
  if (h.fields == 0) return bad("no FIELDS in the header");
  if (h.sizes.size() != h.fields) return bad("SIZE does not list one size per field");
  if (h.types.size() != h.fields) return bad("TYPE does not list one type per field");
  for (size_t i = 0; i < h.fields; ++i) {
    if (!IsPcdFieldType(h.types[i], h.sizes[i])) {
      return bad(absl::StrCat("field ", i + 1, " has TYPE '", absl::CHexEscape(h.types[i]),
                              "' with SIZE ", h.sizes[i], "; PCD knows I/U 1, 2, 4, 8 and F 4, 8"));
    }
  }
  if (h.counts.empty()) h.counts.assign(h.fields, 1);
  if (h.counts.size() != h.fields) return bad("COUNT does not list one count per field");
  if (BodyReadsAsHeader(in, body)) return bad("the data after DATA starts with a header keyword");
  uint64_t point_bytes = 0;
  uint64_t point_elements = 0;
  for (size_t i = 0; i < h.fields; ++i) {
    if (h.counts[i] == 0 || h.counts[i] > (1u << 20)) return bad("implausible COUNT");
    point_bytes += h.sizes[i] * h.counts[i];
    point_elements += h.counts[i];
  }
  uint64_t points = 0;
  uint64_t bytes = 0;
  uint64_t elements = 0;
  if (__builtin_mul_overflow(h.width, h.height, &points) ||
      __builtin_mul_overflow(points, point_bytes, &bytes) ||
      __builtin_mul_overflow(points, point_elements, &elements)) {
    return bad("WIDTH * HEIGHT * point size overflows");
  }
  if (h.data == "binary_compressed") return CheckCompressed(path, in, body, bytes);
  if (h.data == "binary") return CheckPcdBody(path, in, body, bytes);
  // ascii: at least one character per element.
  if (h.data == "ascii") return CheckPcdBody(path, in, body, elements);
  return bad("unknown DATA encoding");
}

absl::Status CheckPlyHeader(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return absl::NotFoundError(absl::StrCat("cannot open ", path));
  const auto bad = [&](const std::string& why) { return Bad(path, "PLY", why); };
  std::string line;
  if (!std::getline(in, line) || Tokens(line) != std::vector<std::string>{"ply"}) {
    return bad("not a PLY file");
  }
  bool binary = false;
  uint64_t needed = 0;
  uint64_t count = 0;
  while (std::getline(in, line)) {
    if (in.tellg() > kMaxHeaderBytes) break;
    const std::vector<std::string> t = Tokens(line);
    if (t.empty()) continue;
    if (t[0] == "end_header") {
      if (needed > Remaining(in, in.tellg())) {
        return bad("header promises more elements than the file holds");
      }
      return absl::OkStatus();
    }
    if (t[0] == "format" && t.size() >= 2) binary = t[1] != "ascii";
    if (t[0] == "element" && (t.size() != 3 || !ToUint(t[2], count))) {
      return bad("malformed element line");
    }
    if (t[0] == "property") {
      const uint64_t size = t.size() >= 3 && t[1] == "list" ? 1
                            : t.size() >= 2                 ? PlyTypeSize(t[1])
                                                            : 0;
      if (size == 0) return bad(absl::StrCat("unknown property '", line, "'"));
      uint64_t add = 0;
      if (__builtin_mul_overflow(count, binary ? size : 1, &add) ||
          __builtin_add_overflow(needed, add, &needed)) {
        return bad("element counts overflow");
      }
    }
  }
  return bad("no end_header");
}

}  // namespace percept::cloud::internal
