#include "server/security/token_auth.h"

#include <openssl/crypto.h>
#include <openssl/sha.h>

#include <atomic>
#include <fstream>
#include <sstream>

#include "absl/strings/ascii.h"
#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"
#include "absl/strings/strip.h"

namespace percept::server {
namespace {

constexpr size_t kMinTokenLength = 16;
std::atomic<const TokenAuth*> installed{nullptr};

bool TokenChar(char c) {
  return absl::ascii_isalnum(static_cast<unsigned char>(c)) ||
         absl::string_view("._~+/=-").find(c) != absl::string_view::npos;
}

}  // namespace

absl::StatusOr<std::unique_ptr<TokenAuth>> TokenAuth::FromFile(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in)
    return absl::NotFoundError(absl::StrCat("auth_tokens_file: cannot read ", path.string()));
  std::stringstream text;
  text << in.rdbuf();
  auto auth = FromText(text.str());
  if (!auth.ok())
    return absl::Status(auth.status().code(),
                        absl::StrCat(path.string(), ": ", auth.status().message()));
  return auth;
}

absl::StatusOr<std::unique_ptr<TokenAuth>> TokenAuth::FromText(absl::string_view text) {
  std::unique_ptr<TokenAuth> auth(new TokenAuth());
  int number = 0;
  for (absl::string_view line : absl::StrSplit(text, '\n')) {
    ++number;
    line = absl::StripAsciiWhitespace(line.substr(0, line.find('#')));
    if (line.empty()) continue;
    const std::vector<absl::string_view> words =
        absl::StrSplit(line, absl::ByAnyChar(" \t"), absl::SkipEmpty());
    const std::string where = absl::StrCat("line ", number);
    if (words.size() != 2 || (words[1] != "reader" && words[1] != "admin")) {
      return absl::InvalidArgumentError(
          absl::StrCat(where, ": expected '<token> reader' or '<token> admin'"));
    }
    const absl::string_view token = words[0];
    if (token.size() < kMinTokenLength || !std::all_of(token.begin(), token.end(), TokenChar)) {
      return absl::InvalidArgumentError(absl::StrCat(where, ": a token needs at least ",
                                                     kMinTokenLength,
                                                     " characters of [A-Za-z0-9._~+/=-]"));
    }
    Entry entry{.digest = {}, .role = words[1] == "admin" ? Role::kAdmin : Role::kReader};
    SHA256(reinterpret_cast<const unsigned char*>(token.data()), token.size(), entry.digest.data());
    auth->tokens_.push_back(entry);
  }
  if (auth->tokens_.empty()) return absl::InvalidArgumentError("no tokens (every call would fail)");
  return auth;
}

bool TokenAuth::NeedsAdmin(absl::string_view rpc) {
  return rpc == "Train" || rpc == "CancelJob" || rpc == "DeleteModel" || rpc == "ImportModel";
}

absl::Status TokenAuth::Check(absl::string_view authorization, absl::string_view rpc) const {
  absl::string_view token = authorization;
  if (!absl::ConsumePrefix(&token, "Bearer ") || token.empty()) {
    return absl::UnauthenticatedError(
        absl::StrCat(rpc, ": send 'authorization: Bearer <token>' metadata"));
  }
  Digest digest{};
  SHA256(reinterpret_cast<const unsigned char*>(token.data()), token.size(), digest.data());
  // Every entry is compared, match or not, so timing does not depend on which.
  int found = -1;
  for (size_t i = 0; i < tokens_.size(); ++i) {
    const bool same = CRYPTO_memcmp(digest.data(), tokens_[i].digest.data(), digest.size()) == 0;
    found = same ? static_cast<int>(i) : found;
  }
  if (found < 0) return absl::UnauthenticatedError(absl::StrCat(rpc, ": unknown bearer token"));
  if (NeedsAdmin(rpc) && tokens_[found].role != Role::kAdmin) {
    return absl::PermissionDeniedError(absl::StrCat(rpc, ": needs a token of role admin"));
  }
  return absl::OkStatus();
}

void InstallTokenAuth(const TokenAuth* auth) { installed.store(auth); }
const TokenAuth* InstalledTokenAuth() { return installed.load(); }

}  // namespace percept::server
