#include "core/learn/min_cut.h"

#include <algorithm>
#include <cmath>

#include <boost/graph/boykov_kolmogorov_max_flow.hpp>
#include <boost/graph/compressed_sparse_row_graph.hpp>

#include "absl/strings/str_cat.h"

namespace percept::learn {
namespace {

// 32-bit vertex and edge indices keep every per-arc array small.
using Graph =
    boost::compressed_sparse_row_graph<boost::directedS, boost::no_property, boost::no_property,
                                       boost::no_property, uint32_t, uint32_t>;
using Vertex = boost::graph_traits<Graph>::vertex_descriptor;
using Edge = boost::graph_traits<Graph>::edge_descriptor;

}  // namespace

// Arcs are laid out sorted by source, so an arc's CSR edge index is its
// position: inner node i owns [offset[i], offset[i + 1]) = i->s, i->t, then
// its pair arcs; s owns s->i at source_arc + i, t owns t->i at
// sink_arc + i. Every arc is paired with its reverse.
struct MinCutGraph::Impl {
  uint32_t nodes = 0;
  size_t pairs = 0;
  Graph graph;
  size_t source_arc = 0, sink_arc = 0;
  std::vector<uint32_t> offset;        // First arc of each inner node.
  std::vector<uint32_t> forward_arc;   // Position of i->j of each pair.
  std::vector<uint32_t> backward_arc;  // Position of j->i.
  std::vector<Edge> reverse;           // Arc position -> reverse edge.
  std::vector<double> capacity, residual;
  std::vector<Edge> predecessor;
  std::vector<boost::default_color_type> color;
  std::vector<long> distance;

  Impl(uint32_t n, const std::vector<std::pair<uint32_t, uint32_t>>& node_pairs)
      : nodes(n), pairs(node_pairs.size()) {
    const Vertex s = n, t = n + 1;
    offset.assign(static_cast<size_t>(n) + 1, 0);
    for (const auto& [i, j] : node_pairs) {
      ++offset[i + 1];
      ++offset[j + 1];
    }
    for (size_t i = 0; i < n; ++i) offset[i + 1] += offset[i] + 2;
    source_arc = offset[n];
    sink_arc = source_arc + n;
    const size_t arcs = sink_arc + n;

    std::vector<std::pair<Vertex, Vertex>> sorted(arcs);
    reverse.resize(arcs);
    // Arc `position` u -> v whose reverse v -> u sits at `twin`.
    auto place = [&](size_t position, Vertex u, Vertex v, size_t twin) {
      sorted[position] = {u, v};
      reverse[position] = Edge(v, static_cast<uint32_t>(twin));
    };
    for (Vertex i = 0; i < n; ++i) {
      place(offset[i], i, s, source_arc + i);
      place(offset[i] + 1, i, t, sink_arc + i);
      place(source_arc + i, s, i, offset[i]);
      place(sink_arc + i, t, i, offset[i] + 1);
    }
    std::vector<uint32_t> cursor(offset.begin(), offset.end() - 1);
    forward_arc.resize(pairs);
    backward_arc.resize(pairs);
    for (size_t p = 0; p < pairs; ++p) {
      const auto [i, j] = node_pairs[p];
      forward_arc[p] = cursor[i]++ + 2;
      backward_arc[p] = cursor[j]++ + 2;
      place(forward_arc[p], i, j, backward_arc[p]);
      place(backward_arc[p], j, i, forward_arc[p]);
    }
    graph = Graph(boost::edges_are_sorted, sorted.begin(), sorted.end(), n + 2);
    capacity.assign(arcs, 0.0);
    residual.assign(arcs, 0.0);
    predecessor.resize(static_cast<size_t>(n) + 2);
    color.resize(static_cast<size_t>(n) + 2);
    distance.resize(static_cast<size_t>(n) + 2);
  }
};

MinCutGraph::MinCutGraph(uint32_t num_nodes,
                         const std::vector<std::pair<uint32_t, uint32_t>>& pairs)
    : impl_(std::make_unique<Impl>(num_nodes, pairs)) {}
MinCutGraph::~MinCutGraph() = default;
MinCutGraph::MinCutGraph(MinCutGraph&&) noexcept = default;
MinCutGraph& MinCutGraph::operator=(MinCutGraph&&) noexcept = default;

uint32_t MinCutGraph::num_nodes() const { return impl_->nodes; }
size_t MinCutGraph::num_pairs() const { return impl_->pairs; }

double MinCutGraph::Solve(const std::vector<double>& source, const std::vector<double>& sink,
                          const std::vector<double>& forward, const std::vector<double>& backward,
                          std::vector<uint8_t>* on_sink_side) {
  Impl& g = *impl_;
  const size_t n = g.nodes;
  double offset = 0;
  for (size_t i = 0; i < n; ++i) {
    // Exactly one of s->i and i->t is cut, so a common part is a constant.
    const double common = std::min(source[i], sink[i]);
    offset += common;
    g.capacity[g.source_arc + i] = source[i] - common;
    g.capacity[g.offset[i] + 1] = sink[i] - common;
  }
  for (size_t p = 0; p < g.pairs; ++p) {
    g.capacity[g.forward_arc[p]] = forward[p];
    g.capacity[g.backward_arc[p]] = backward[p];
  }
  const auto edge_index = boost::get(boost::edge_index, g.graph);
  const auto vertex_index = boost::get(boost::vertex_index, g.graph);
  const double flow = boost::boykov_kolmogorov_max_flow(
      g.graph, boost::make_iterator_property_map(g.capacity.begin(), edge_index),
      boost::make_iterator_property_map(g.residual.begin(), edge_index),
      boost::make_iterator_property_map(g.reverse.begin(), edge_index),
      boost::make_iterator_property_map(g.predecessor.begin(), vertex_index),
      boost::make_iterator_property_map(g.color.begin(), vertex_index),
      boost::make_iterator_property_map(g.distance.begin(), vertex_index), vertex_index,
      static_cast<Vertex>(n), static_cast<Vertex>(n + 1));
  on_sink_side->resize(n);
  for (size_t i = 0; i < n; ++i) {
    (*on_sink_side)[i] = g.color[i] == boost::black_color ? 0 : 1;
  }
  return flow + offset;
}

absl::Status BinaryEnergy::Validate() const {
  if (cost0.size() != cost1.size()) {
    return absl::InvalidArgumentError(
        absl::StrCat("cost0/cost1: ", cost0.size(), " and ", cost1.size(), " nodes"));
  }
  for (size_t i = 0; i < cost0.size(); ++i) {
    if (!std::isfinite(cost0[i]) || !std::isfinite(cost1[i])) {
      return absl::InvalidArgumentError(absl::StrCat("cost of node ", i, " is not finite"));
    }
  }
  for (size_t p = 0; p < pairs.size(); ++p) {
    const BinaryPairTerm& t = pairs[p];
    if (t.i >= cost0.size() || t.j >= cost0.size() || t.i == t.j) {
      return absl::InvalidArgumentError(
          absl::StrCat("pair ", p, ": nodes (", t.i, ", ", t.j, ") of ", cost0.size()));
    }
    if (!std::isfinite(t.e00) || !std::isfinite(t.e01) || !std::isfinite(t.e10) ||
        !std::isfinite(t.e11)) {
      return absl::InvalidArgumentError(absl::StrCat("pair ", p, ": non-finite term"));
    }
    const double excess = t.e00 + t.e11 - t.e01 - t.e10;
    const double scale =
        std::max({1.0, std::abs(t.e00), std::abs(t.e01), std::abs(t.e10), std::abs(t.e11)});
    if (excess > 1e-12 * scale) {
      return absl::InvalidArgumentError(
          absl::StrCat("pair ", p, ": not submodular (e00 + e11 - e01 - e10 = ", excess, ")"));
    }
  }
  return absl::OkStatus();
}

double BinaryEnergy::Evaluate(const std::vector<uint8_t>& x) const {
  double e = 0;
  for (size_t i = 0; i < cost0.size(); ++i) e += x[i] ? cost1[i] : cost0[i];
  for (const BinaryPairTerm& t : pairs) {
    const int code = 2 * (x[t.i] ? 1 : 0) + (x[t.j] ? 1 : 0);
    e += code == 0 ? t.e00 : code == 1 ? t.e01 : code == 2 ? t.e10 : t.e11;
  }
  return e;
}

absl::StatusOr<BinaryMinimum> MinimizeBinary(const BinaryEnergy& energy) {
  if (absl::Status status = energy.Validate(); !status.ok()) return status;
  const size_t n = energy.cost0.size();
  BinaryMinimum result;
  if (n == 0) return result;
  // E_p = e00 + (e10 - e00) x_i + (e11 - e10) x_j + (e01 + e10 - e00 - e11) (1 - x_i) x_j.
  std::vector<double> sink = energy.cost0, source = energy.cost1;
  std::vector<std::pair<uint32_t, uint32_t>> pairs;
  std::vector<double> forward, backward(energy.pairs.size(), 0.0);
  pairs.reserve(energy.pairs.size());
  forward.reserve(energy.pairs.size());
  for (const BinaryPairTerm& t : energy.pairs) {
    source[t.i] += t.e10 - t.e00;
    source[t.j] += t.e11 - t.e10;
    pairs.emplace_back(t.i, t.j);
    forward.push_back(std::max(0.0, t.e01 + t.e10 - t.e00 - t.e11));
  }
  for (size_t i = 0; i < n; ++i) {
    const double low = std::min(source[i], sink[i]);
    source[i] -= low;
    sink[i] -= low;
  }
  MinCutGraph graph(static_cast<uint32_t>(n), pairs);
  graph.Solve(source, sink, forward, backward, &result.x);
  result.energy = energy.Evaluate(result.x);
  return result;
}

}  // namespace percept::learn
