#include "core/kitchen/octree.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include <Eigen/Eigenvalues>

namespace percept::kitchen {
namespace {

uint64_t Spread(uint32_t v) {
  uint64_t x = v & 0x1fffff;
  x = (x | x << 32) & 0x1f00000000ffffULL;
  x = (x | x << 16) & 0x1f0000ff0000ffULL;
  x = (x | x << 8) & 0x100f00f00f00f00fULL;
  x = (x | x << 4) & 0x10c30c30c30c30c3ULL;
  x = (x | x << 2) & 0x1249249249249249ULL;
  return x;
}

Eigen::AlignedBox3d Bounds(const cloud::Points& points, const std::vector<uint32_t>& indices) {
  Eigen::AlignedBox3d box;
  for (uint32_t i : indices) box.extend(points[i].cast<double>());
  return box;
}

}  // namespace

uint64_t MortonCode(uint32_t x, uint32_t y, uint32_t z) {
  return Spread(x) | Spread(y) << 1 | Spread(z) << 2;
}

std::pair<size_t, size_t> MortonIndex::CellRange(size_t rank, int level) const {
  const int shift = 3 * (depth_ - level);
  const uint64_t prefix = shift >= 64 ? 0 : codes_[rank] >> shift;
  const auto lo = std::partition_point(codes_.begin(), codes_.begin() + rank, [&](uint64_t c) {
    return (shift >= 64 ? 0 : c >> shift) < prefix;
  });
  const auto hi = std::partition_point(codes_.begin() + rank, codes_.end(), [&](uint64_t c) {
    return (shift >= 64 ? 0 : c >> shift) <= prefix;
  });
  return {static_cast<size_t>(lo - codes_.begin()), static_cast<size_t>(hi - codes_.begin())};
}

std::vector<std::pair<uint32_t, uint32_t>> MortonIndex::Cells(int level) const {
  std::vector<std::pair<uint32_t, uint32_t>> cells;
  const int shift = 3 * (depth_ - level);
  size_t begin = 0;
  for (size_t r = 1; r <= codes_.size(); ++r) {
    if (r == codes_.size() || (codes_[r] >> shift) != (codes_[begin] >> shift)) {
      cells.emplace_back(static_cast<uint32_t>(begin), static_cast<uint32_t>(r));
      begin = r;
    }
  }
  if (codes_.empty()) cells.clear();
  return cells;
}

int LinearOctree::DepthForCell(const cloud::Points& points, const std::vector<uint32_t>& indices,
                               double cell) {
  const Eigen::AlignedBox3d box = Bounds(points, indices);
  const double size = indices.empty() ? 1.0 : std::max(box.sizes().maxCoeff(), 1e-6);
  const int depth = static_cast<int>(std::lround(std::log2(size / cell)));
  return std::clamp(depth, 1, 21);
}

LinearOctree LinearOctree::Build(const cloud::Points& points, const std::vector<uint32_t>& indices,
                                 int depth) {
  LinearOctree t;
  depth = std::clamp(depth, 1, 21);
  const Eigen::AlignedBox3d box = Bounds(points, indices);
  t.origin_ = indices.empty() ? Eigen::Vector3d::Zero() : box.min();
  t.size_ = indices.empty() ? 1.0 : std::max(box.sizes().maxCoeff(), 1e-6) * (1 + 1e-6);
  t.index_ = MortonIndex({}, depth);
  std::vector<std::pair<uint64_t, uint32_t>> keyed(indices.size());
  for (size_t k = 0; k < indices.size(); ++k) keyed[k] = {0, indices[k]};
  // Codes at full depth first, then truncate to `depth`.
  LinearOctree full = t;
  full.index_ = MortonIndex({}, 21);
  for (auto& [code, i] : keyed) code = full.CodeOf(points[i]) >> (3 * (21 - depth));
  std::sort(keyed.begin(), keyed.end());
  std::vector<uint64_t> codes(keyed.size());
  t.order_.resize(keyed.size());
  for (size_t k = 0; k < keyed.size(); ++k) {
    codes[k] = keyed[k].first;
    t.order_[k] = keyed[k].second;
  }
  t.index_ = MortonIndex(std::move(codes), depth);
  return t;
}

double LinearOctree::CellSize(int level) const { return size_ / std::ldexp(1.0, level); }

uint64_t LinearOctree::CodeOf(const Eigen::Vector3f& p) const {
  const double scale = std::ldexp(1.0, 21) / size_;
  auto cell = [&](int axis) {
    const double c = std::floor((p[axis] - origin_[axis]) * scale);
    return static_cast<uint32_t>(std::clamp(c, 0.0, std::ldexp(1.0, 21) - 1));
  };
  return MortonCode(cell(0), cell(1), cell(2));
}

std::vector<LodCell> LinearOctree::LevelOfDetail(const cloud::Points& points, int level,
                                                 const std::vector<uint8_t>& keep) const {
  std::vector<LodCell> out;
  for (const auto& [begin, end] : index_.Cells(level)) {
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    Eigen::Matrix3d outer = Eigen::Matrix3d::Zero();
    int n = 0;
    for (uint32_t r = begin; r < end; ++r) {
      const uint32_t i = order_[r];
      if (!keep.empty() && !keep[i]) continue;
      const Eigen::Vector3d p = points[i].cast<double>();
      sum += p;
      outer += p * p.transpose();
      ++n;
    }
    if (n == 0) continue;
    LodCell c;
    c.begin = begin;
    c.end = end;
    const Eigen::Vector3d mean = sum / n;
    c.centroid = mean.cast<float>();
    if (n >= 3) {
      const Eigen::Matrix3d cov = outer / n - mean * mean.transpose();
      Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov);
      c.normal = eig.eigenvectors().col(0).cast<float>();
      const double total = eig.eigenvalues().sum();
      c.curvature = total > 0 ? static_cast<float>(eig.eigenvalues()(0) / total) : 0.f;
    }
    out.push_back(c);
  }
  return out;
}

bool SampleLocalized(const MortonIndex& index, int min_level, std::mt19937_64& rng,
                     std::array<uint32_t, 3>* sample) {
  if (index.size() < 3) return false;
  const size_t p1 = std::uniform_int_distribution<size_t>(0, index.size() - 1)(rng);
  const int top = std::max(min_level, index.depth() - 1);
  const int level = std::uniform_int_distribution<int>(std::min(min_level, top), top)(rng);
  const auto [begin, end] = index.CellRange(p1, level);
  if (end - begin < 3) return false;
  std::uniform_int_distribution<size_t> pick(begin, end - 1);
  size_t p2 = pick(rng), p3 = pick(rng);
  for (int tries = 0; (p2 == p1) && tries < 16; ++tries) p2 = pick(rng);
  for (int tries = 0; (p3 == p1 || p3 == p2) && tries < 16; ++tries) p3 = pick(rng);
  if (p2 == p1 || p3 == p1 || p3 == p2) return false;
  *sample = {static_cast<uint32_t>(p1), static_cast<uint32_t>(p2), static_cast<uint32_t>(p3)};
  return true;
}

}  // namespace percept::kitchen
