// Bayesian logic network: parsing, grounding, learning by counting and
// exact inference checked against brute-force enumeration.
#include "core/bln/network.h"

#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "absl/strings/str_cat.h"

namespace percept::bln {
namespace {

constexpr char kModel[] = R"(
# a small relational model
type obj comp
function cls(obj) : classes
function size(obj) : {small, large}
function ctype(comp) : {x, y}
function rel(comp, comp) : learned
relation has(obj, comp)
relation before(comp, comp)
query cls
fragment cls(O)
fragment [attr] size(O) | cls(O)
fragment ctype(C) | cls(O) : has(O, C)
fragment [rel] rel(C, D) | ctype(C), ctype(D), cls(O) : has(O, C), has(O, D), before(C, D)
)";

Network MakeNetwork(uint32_t seed) {
  auto d = Declarations::Parse(kModel);
  EXPECT_TRUE(d.ok()) << d.status();
  auto net = Network::Create(*d, {"a", "b", "c"}, {{"rel", {"u", "v", "w"}}});
  EXPECT_TRUE(net.ok()) << net.status();
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.05, 1.0);
  for (size_t k = 0; k < net->declarations().fragments.size(); ++k) {
    const int child = net->declarations().fragments[k].child.function;
    const size_t card = net->Domain(child).size();
    std::vector<double> table(net->CptSize(static_cast<int>(k)));
    for (size_t row = 0; row < table.size(); row += card) {
      double total = 0;
      for (size_t v = 0; v < card; ++v) total += table[row + v] = u(rng);
      for (size_t v = 0; v < card; ++v) table[row + v] /= total;
    }
    EXPECT_TRUE(net->SetCpt(static_cast<int>(k), table).ok());
  }
  return *std::move(net);
}

World ThreeComponents() {
  World w;
  w.entities = {{"obj", {"o1"}}, {"comp", {"c1", "c2", "c3"}}};
  w.facts["has"] = {{"o1", "c1"}, {"o1", "c2"}, {"o1", "c3"}};
  w.facts["before"] = {{"c1", "c2"}, {"c1", "c3"}, {"c2", "c3"}};
  return w;
}

// P(query | evidence) by summing the full joint over every hidden value.
std::vector<double> BruteForce(const Network& net, const GroundNetwork& g, int query) {
  std::vector<int> hidden;
  for (size_t i = 0; i < g.nodes.size(); ++i) {
    if (g.nodes[i].value < 0) hidden.push_back(static_cast<int>(i));
  }
  std::vector<int> value(g.nodes.size());
  for (size_t i = 0; i < g.nodes.size(); ++i) value[i] = g.nodes[i].value;
  std::vector<double> posterior(net.Domain(g.nodes[query].function).size(), 0.0);
  std::vector<int> a(hidden.size(), 0);
  while (true) {
    for (size_t k = 0; k < hidden.size(); ++k) value[hidden[k]] = a[k];
    double joint = 1;
    for (const GroundNode& n : g.nodes) {
      size_t index = 0;
      for (int p : n.parents) index = index * net.Domain(g.nodes[p].function).size() + value[p];
      index = index * net.Domain(n.function).size() + value[&n - g.nodes.data()];
      joint *= net.Cpt(n.fragment)[index];
    }
    posterior[value[query]] += joint;
    size_t k = hidden.size();
    while (k > 0 &&
           ++a[k - 1] == static_cast<int>(net.Domain(g.nodes[hidden[k - 1]].function).size()))
      a[--k] = 0;
    if (k == 0) break;
  }
  double total = 0;
  for (double p : posterior) total += p;
  for (double& p : posterior) p /= total;
  return posterior;
}

TEST(Declarations, ParsesAndPrintsBackTheSameModel) {
  auto d = Declarations::Parse(kModel);
  ASSERT_TRUE(d.ok()) << d.status();
  EXPECT_EQ(d->types.size(), 2u);
  EXPECT_EQ(d->fragments.size(), 4u);
  EXPECT_EQ(d->fragments[3].vars, (std::vector<std::string>{"C", "D", "O"}));
  auto again = Declarations::Parse(d->ToText());
  ASSERT_TRUE(again.ok()) << again.status();
  EXPECT_EQ(again->ToText(), d->ToText());
  EXPECT_EQ(d->Without({"rel"}).fragments.size(), 3u);
}

TEST(Declarations, NamesTheBadLine) {
  auto d = Declarations::Parse("type a\nfunction f(b) : {x, y}\nquery f\n");
  ASSERT_FALSE(d.ok());
  EXPECT_NE(d.status().message().find("line 2"), std::string::npos) << d.status();
  EXPECT_FALSE(Declarations::Parse("type a\nfunction f(a) : {x, y}\n").ok());  // No query.
  EXPECT_FALSE(Declarations::Parse("type a\nfunction f(a) : {x}\nquery f\n").ok());
}

TEST(Grounding, MaterializesOneNodePerBindingUnderThePreconditions) {
  const Network net = MakeNetwork(1);
  auto g = net.Ground(ThreeComponents());
  ASSERT_TRUE(g.ok()) << g.status();
  // cls, size, 3 ctype, 3 ordered rel pairs.
  EXPECT_EQ(g->nodes.size(), 8u);
  const int rel = g->Find("rel(c1,c3)");
  ASSERT_GE(rel, 0);
  EXPECT_EQ(g->nodes[rel].parents,
            (std::vector<int>{g->Find("ctype(c1)"), g->Find("ctype(c3)"), g->Find("cls(o1)")}));
  EXPECT_LT(g->Find("rel(c3,c1)"), 0);
}

TEST(Inference, EqualsBruteForceEnumerationWithHiddenComponents) {
  for (uint32_t seed = 1; seed <= 5; ++seed) {
    const Network net = MakeNetwork(seed);
    World w = ThreeComponents();
    w.evidence = {
        {"size(o1)", "large"}, {"ctype(c2)", "y"}, {"rel(c1,c2)", "w"}, {"rel(c2,c3)", "u"}};
    auto g = net.Ground(w);
    ASSERT_TRUE(g.ok()) << g.status();
    for (const char* query : {"cls(o1)", "ctype(c1)", "rel(c1,c3)"}) {
      const int q = g->Find(query);
      auto ve = net.Posterior(*g, q);
      ASSERT_TRUE(ve.ok()) << ve.status();
      const auto exact = BruteForce(net, *g, q);
      ASSERT_EQ(ve->size(), exact.size());
      for (size_t k = 0; k < exact.size(); ++k) EXPECT_NEAR((*ve)[k], exact[k], 1e-12) << query;
    }
  }
}

TEST(Inference, TwoObjectsAreIndependentGivenNoSharedComponents) {
  const Network net = MakeNetwork(7);
  World w;
  w.entities = {{"obj", {"o1", "o2"}}, {"comp", {"c1", "c2"}}};
  w.facts["has"] = {{"o1", "c1"}, {"o2", "c2"}};
  w.evidence = {{"ctype(c1)", "x"}, {"ctype(c2)", "y"}, {"size(o2)", "small"}};
  auto g = net.Ground(w);
  ASSERT_TRUE(g.ok());
  auto p = net.Posterior(*g, g->Find("cls(o1)"));
  ASSERT_TRUE(p.ok());
  const auto exact = BruteForce(net, *g, g->Find("cls(o1)"));
  for (size_t k = 0; k < exact.size(); ++k) EXPECT_NEAR((*p)[k], exact[k], 1e-12);
}

TEST(Learning, CountsWithLaplaceSmoothingExactly) {
  auto d = Declarations::Parse(kModel);
  ASSERT_TRUE(d.ok());
  auto net = Network::Create(*d, {"a", "b", "c"}, {{"rel", {"u", "v", "w"}}});
  ASSERT_TRUE(net.ok());
  std::vector<World> worlds;
  // cls: a x3, b x1; size given a: small x2, large x1; given b: large x1.
  const std::vector<std::pair<std::string, std::string>> data = {
      {"a", "small"}, {"a", "small"}, {"a", "large"}, {"b", "large"}};
  for (size_t i = 0; i < data.size(); ++i) {
    World w;
    const std::string o = absl::StrCat("o", i);
    w.entities["obj"] = {o};
    w.evidence = {{GroundKey("cls", {o}), data[i].first}, {GroundKey("size", {o}), data[i].second}};
    worlds.push_back(w);
  }
  ASSERT_TRUE(net->Learn(worlds, 1.0, {}).ok());
  const auto& prior = net->Cpt(0);
  EXPECT_DOUBLE_EQ(prior[0], 4.0 / 7);  // (3 + 1) / (4 + 3)
  EXPECT_DOUBLE_EQ(prior[1], 2.0 / 7);
  EXPECT_DOUBLE_EQ(prior[2], 1.0 / 7);
  const auto& size = net->Cpt(1);  // Rows a, b, c; columns small, large.
  EXPECT_DOUBLE_EQ(size[0], 3.0 / 5);
  EXPECT_DOUBLE_EQ(size[1], 2.0 / 5);
  EXPECT_DOUBLE_EQ(size[2], 1.0 / 3);
  EXPECT_DOUBLE_EQ(size[3], 2.0 / 3);
  EXPECT_DOUBLE_EQ(size[4], 0.5);  // No data for c: uniform.
}

TEST(Grounding, RejectsTwoFragmentsForOneVariableAndMissingParents) {
  auto d = Declarations::Parse(
      "type t\nfunction f(t) : {p, q}\nfunction g(t) : {p, q}\nquery f\n"
      "fragment f(X)\nfragment f(X) | g(X)\nfragment g(X)\n");
  ASSERT_TRUE(d.ok()) << d.status();
  auto net = Network::Create(*d, {}, {});
  ASSERT_TRUE(net.ok());
  World w;
  w.entities["t"] = {"a"};
  EXPECT_FALSE(net->Ground(w).ok());
  auto lonely = Declarations::Parse(
      "type t\nfunction f(t) : {p, q}\nfunction g(t) : {p, q}\nquery f\nfragment f(X) | g(X)\n");
  ASSERT_TRUE(lonely.ok());
  auto net2 = Network::Create(*lonely, {}, {});
  ASSERT_TRUE(net2.ok());
  auto g = net2->Ground(w);
  ASSERT_FALSE(g.ok());
  EXPECT_NE(g.status().message().find("g(a)"), std::string::npos) << g.status();
}

}  // namespace
}  // namespace percept::bln
