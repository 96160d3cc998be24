#include "core/bln/declarations.h"

#include <algorithm>
#include <cctype>
#include <fstream>
#include <sstream>

#include "absl/strings/ascii.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "absl/strings/str_split.h"
#include "absl/strings/strip.h"

namespace percept::bln {
namespace {

bool IsName(absl::string_view s) {
  if (s.empty() || !(std::isalpha(static_cast<unsigned char>(s[0])) || s[0] == '_')) return false;
  return std::all_of(s.begin(), s.end(), [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' || c == '.';
  });
}

std::vector<std::string> SplitList(absl::string_view text) {
  std::vector<std::string> out;
  for (absl::string_view part : absl::StrSplit(text, ',')) {
    out.emplace_back(absl::StripAsciiWhitespace(part));
  }
  return out;
}

// "name(a, b)" -> name, {a, b}. Splits a comma list of such terms too.
absl::Status ParseCall(absl::string_view text, std::string* name, std::vector<std::string>* args) {
  const size_t open = text.find('('), close = text.rfind(')');
  if (open == absl::string_view::npos || close != text.size() - 1 || close < open) {
    return absl::InvalidArgumentError(absl::StrCat("expected NAME(ARGS), got '", text, "'"));
  }
  *name = std::string(absl::StripAsciiWhitespace(absl::string_view(text.data(), open)));
  *args = SplitList(text.substr(open + 1, close - open - 1));
  if (!IsName(*name)) return absl::InvalidArgumentError(absl::StrCat("bad name '", *name, "'"));
  for (const auto& a : *args) {
    if (!IsName(a)) return absl::InvalidArgumentError(absl::StrCat("bad argument '", a, "'"));
  }
  return absl::OkStatus();
}

std::vector<std::string> SplitTerms(absl::string_view text) {
  std::vector<std::string> out;
  int depth = 0;
  std::string current;
  for (char c : text) {
    if (c == '(') ++depth;
    if (c == ')') --depth;
    if (c == ',' && depth == 0) {
      out.emplace_back(absl::StripAsciiWhitespace(current));
      current.clear();
    } else {
      current += c;
    }
  }
  const std::string last(absl::StripAsciiWhitespace(current));
  if (!last.empty()) out.push_back(last);
  return out;
}

class Parser {
 public:
  absl::Status Line(absl::string_view line) {
    const size_t space = line.find_first_of(" \t");
    const absl::string_view keyword = line.substr(0, space);
    const absl::string_view rest =
        space == absl::string_view::npos ? absl::string_view() : StripView(line.substr(space));
    if (keyword == "type") return Types(rest);
    if (keyword == "function") return AddFunction(rest, false);
    if (keyword == "relation") return AddFunction(rest, true);
    if (keyword == "query") return Query(rest);
    if (keyword == "fragment") return AddFragment(rest);
    return absl::InvalidArgumentError(absl::StrCat("unknown statement '", keyword, "'"));
  }

  absl::StatusOr<Declarations> Finish() {
    if (d_.query < 0) return absl::InvalidArgumentError("no query statement");
    return std::move(d_);
  }

 private:
  static absl::string_view StripView(absl::string_view s) { return absl::StripAsciiWhitespace(s); }

  absl::Status Types(absl::string_view rest) {
    for (absl::string_view t : absl::StrSplit(rest, ' ', absl::SkipWhitespace())) {
      if (!IsName(t)) return absl::InvalidArgumentError(absl::StrCat("bad type name '", t, "'"));
      d_.types.emplace_back(t);
    }
    return absl::OkStatus();
  }

  absl::Status AddFunction(absl::string_view rest, bool relation) {
    Function f;
    f.relation = relation;
    absl::string_view call = rest;
    absl::string_view domain;
    if (!relation) {
      const size_t colon = rest.rfind(':');
      if (colon == absl::string_view::npos)
        return absl::InvalidArgumentError("function needs ': DOMAIN'");
      call = StripView(rest.substr(0, colon));
      domain = StripView(rest.substr(colon + 1));
    }
    if (auto s = ParseCall(call, &f.name, &f.arg_types); !s.ok()) return s;
    for (const auto& t : f.arg_types) {
      if (std::find(d_.types.begin(), d_.types.end(), t) == d_.types.end())
        return absl::InvalidArgumentError(absl::StrCat("unknown type '", t, "'"));
    }
    if (d_.FindFunction(f.name) >= 0)
      return absl::InvalidArgumentError(absl::StrCat("'", f.name, "' declared twice"));
    if (!relation) {
      if (auto s = Domain(domain, &f); !s.ok()) return s;
    }
    d_.functions.push_back(std::move(f));
    return absl::OkStatus();
  }

  static absl::Status Domain(absl::string_view domain, Function* f) {
    if (domain == "classes") {
      f->domain = Function::Domain::kClasses;
    } else if (domain == "learned") {
      f->domain = Function::Domain::kLearned;
    } else if (domain.size() >= 2 && domain.front() == '{' && domain.back() == '}') {
      f->values = SplitList(domain.substr(1, domain.size() - 2));
      for (const auto& v : f->values) {
        if (!IsName(v)) return absl::InvalidArgumentError(absl::StrCat("bad value '", v, "'"));
      }
      if (f->values.size() < 2) return absl::InvalidArgumentError("a domain needs >= 2 values");
    } else {
      return absl::InvalidArgumentError(
          absl::StrCat("domain must be classes, learned or {v1, v2, ...}; got '", domain, "'"));
    }
    return absl::OkStatus();
  }

  absl::Status Query(absl::string_view rest) {
    d_.query = d_.FindFunction(rest);
    if (d_.query < 0 || d_.functions[d_.query].relation)
      return absl::InvalidArgumentError(absl::StrCat("query '", rest, "' is not a function"));
    return absl::OkStatus();
  }

  absl::Status MakeTerm(absl::string_view text, bool want_relation, Fragment* fr, Term* term) {
    std::string name;
    std::vector<std::string> args;
    if (auto s = ParseCall(text, &name, &args); !s.ok()) return s;
    term->function = d_.FindFunction(name);
    if (term->function < 0)
      return absl::InvalidArgumentError(absl::StrCat("'", name, "' is not declared"));
    const Function& f = d_.functions[term->function];
    if (f.relation != want_relation) {
      return absl::InvalidArgumentError(absl::StrCat(
          "'", name, want_relation ? "' is not a relation" : "' is a relation, not a function"));
    }
    if (args.size() != f.arg_types.size())
      return absl::InvalidArgumentError(
          absl::StrCat("'", name, "' takes ", f.arg_types.size(), " arguments"));
    for (size_t i = 0; i < args.size(); ++i) {
      const auto it = std::find(fr->vars.begin(), fr->vars.end(), args[i]);
      if (it == fr->vars.end()) {
        fr->vars.push_back(args[i]);
        fr->var_types.push_back(f.arg_types[i]);
      } else if (fr->var_types[it - fr->vars.begin()] != f.arg_types[i]) {
        return absl::InvalidArgumentError(absl::StrCat("variable ", args[i], " has two types"));
      }
    }
    term->vars = std::move(args);
    return absl::OkStatus();
  }

  absl::Status AddFragment(absl::string_view rest) {
    Fragment fr;
    if (!rest.empty() && rest.front() == '[') {
      const size_t close = rest.find(']');
      if (close == absl::string_view::npos) return absl::InvalidArgumentError("unclosed '['");
      fr.group = std::string(StripView(rest.substr(1, close - 1)));
      rest = StripView(rest.substr(close + 1));
    }
    absl::string_view conditions;
    if (const size_t colon = rest.find(':'); colon != absl::string_view::npos) {
      conditions = StripView(rest.substr(colon + 1));
      rest = StripView(rest.substr(0, colon));
    }
    absl::string_view parents;
    if (const size_t bar = rest.find('|'); bar != absl::string_view::npos) {
      parents = StripView(rest.substr(bar + 1));
      rest = StripView(rest.substr(0, bar));
    }
    if (auto s = MakeTerm(rest, false, &fr, &fr.child); !s.ok()) return s;
    for (const auto& p : SplitTerms(parents)) {
      fr.parents.emplace_back();
      if (auto s = MakeTerm(p, false, &fr, &fr.parents.back()); !s.ok()) return s;
    }
    for (const auto& c : SplitTerms(conditions)) {
      fr.conditions.emplace_back();
      if (auto s = MakeTerm(c, true, &fr, &fr.conditions.back()); !s.ok()) return s;
    }
    d_.fragments.push_back(std::move(fr));
    return absl::OkStatus();
  }

  Declarations d_;
};

std::string TermText(const Declarations& d, const Term& t) {
  return absl::StrCat(d.functions[t.function].name, "(", absl::StrJoin(t.vars, ", "), ")");
}

}  // namespace

absl::StatusOr<Declarations> Declarations::Parse(absl::string_view text) {
  Parser parser;
  int number = 0;
  for (absl::string_view raw : absl::StrSplit(text, '\n')) {
    ++number;
    const size_t hash = raw.find('#');
    const absl::string_view line =
        absl::StripAsciiWhitespace(hash == absl::string_view::npos ? raw : raw.substr(0, hash));
    if (line.empty()) continue;
    if (auto s = parser.Line(line); !s.ok()) {
      return absl::InvalidArgumentError(absl::StrCat("line ", number, ": ", s.message()));
    }
  }
  return parser.Finish();
}

absl::StatusOr<Declarations> Declarations::Load(const std::string& path) {
  std::ifstream in(path);
  if (!in) return absl::NotFoundError(absl::StrCat("cannot read ", path));
  std::stringstream buffer;
  buffer << in.rdbuf();
  auto parsed = Parse(buffer.str());
  if (!parsed.ok())
    return absl::InvalidArgumentError(absl::StrCat(path, ": ", parsed.status().message()));
  return parsed;
}

std::string Declarations::ToText() const {
  std::string out = absl::StrCat("type ", absl::StrJoin(types, " "), "\n");
  for (const Function& f : functions) {
    absl::StrAppend(&out, f.relation ? "relation " : "function ", f.name, "(",
                    absl::StrJoin(f.arg_types, ", "), ")");
    if (!f.relation) {
      switch (f.domain) {
        case Function::Domain::kClasses:
          absl::StrAppend(&out, " : classes");
          break;
        case Function::Domain::kLearned:
          absl::StrAppend(&out, " : learned");
          break;
        default:
          absl::StrAppend(&out, " : {", absl::StrJoin(f.values, ", "), "}");
      }
    }
    absl::StrAppend(&out, "\n");
  }
  absl::StrAppend(&out, "query ", functions[query].name, "\n");
  for (const Fragment& fr : fragments) {
    absl::StrAppend(&out, "fragment ");
    if (!fr.group.empty()) absl::StrAppend(&out, "[", fr.group, "] ");
    absl::StrAppend(&out, TermText(*this, fr.child));
    auto join = [&](const std::vector<Term>& terms) {
      std::vector<std::string> parts;
      for (const auto& t : terms) parts.push_back(TermText(*this, t));
      return absl::StrJoin(parts, ", ");
    };
    if (!fr.parents.empty()) absl::StrAppend(&out, " | ", join(fr.parents));
    if (!fr.conditions.empty()) absl::StrAppend(&out, " : ", join(fr.conditions));
    absl::StrAppend(&out, "\n");
  }
  return out;
}

int Declarations::FindFunction(absl::string_view name) const {
  for (size_t i = 0; i < functions.size(); ++i) {
    if (functions[i].name == name) return static_cast<int>(i);
  }
  return -1;
}

Declarations Declarations::Without(const std::vector<std::string>& groups) const {
  Declarations out = *this;
  out.fragments.clear();
  for (const Fragment& fr : fragments) {
    if (std::find(groups.begin(), groups.end(), fr.group) == groups.end())
      out.fragments.push_back(fr);
  }
  return out;
}

}  // namespace percept::bln
