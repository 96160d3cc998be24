// Declarations of a Bayesian logic network (bln paper, section VII): the
// types, functions and relations D, the fragments F (conditional
// distributions of a function given parent functions, applicable under
// preconditions) and the query function. Hard constraints L are not
// supported (the paper's model has none). Parsed from a text model file;
// data/bln/tabletop.bln is the default, the structure of the paper's Fig. 7.
//
// Model file format, one statement per line, '#' starts a comment:
//
//   type NAME...                              entity types
//   function NAME(TYPE, ...) : DOMAIN         a random variable per argument tuple;
//       DOMAIN is `classes` (the categories the model learns), `learned`
//       (the values seen in training, e.g. EM clusters), or {v1, v2, ...}
//   relation NAME(TYPE, ...)                  a logical (given) relation: a fact
//                                             or not; used only as a precondition
//   query NAME                                the function inference answers for
//   fragment [GROUP] CHILD(V, ...) | PARENT(V, ...), ... : COND(V, ...), ...
//       the CPD of CHILD given the parents, for every binding of the
//       variables (capitalized names) to entities of the argument types
//       under which every precondition COND is a fact. `| ...` and `: ...`
//       are optional; GROUP (optional) names a feature group that a model
//       can leave out (the ablations of Table I).
//
// Each ground variable may get at most one fragment. Arguments are typed by
// position; a variable has one type across the fragment.
#pragma once

#include <string>
#include <vector>
#include "absl/strings/string_view.h"

#include "absl/status/statusor.h"

namespace percept::bln {

struct Function {
  enum class Domain { kListed, kClasses, kLearned };
  std::string name;
  std::vector<std::string> arg_types;
  bool relation = false;  // A precondition, not a random variable.
  Domain domain = Domain::kListed;
  std::vector<std::string> values;  // kListed: as written.
};

struct Term {
  int function = -1;              // Index into Declarations::functions.
  std::vector<std::string> vars;  // Variable names, one per argument.
};

struct Fragment {
  std::string group;  // "" when none.
  Term child;
  std::vector<Term> parents;
  std::vector<Term> conditions;        // Relations that must hold.
  std::vector<std::string> vars;       // Distinct variables, first appearance order.
  std::vector<std::string> var_types;  // Their types.
};

struct Declarations {
  std::vector<std::string> types;
  std::vector<Function> functions;
  std::vector<Fragment> fragments;
  int query = -1;  // Function index.

  // INVALID_ARGUMENT naming the line for any error.
  static absl::StatusOr<Declarations> Parse(absl::string_view text);
  static absl::StatusOr<Declarations> Load(const std::string& path);
  std::string ToText() const;  // Parses back to the same declarations.

  int FindFunction(absl::string_view name) const;  // -1 when absent.
  // A copy without the fragments of the given groups.
  Declarations Without(const std::vector<std::string>& groups) const;
};

}  // namespace percept::bln
