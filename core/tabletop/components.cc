#include "core/tabletop/components.h"

#include <algorithm>
#include <cmath>
#include <deque>
#include <map>
#include <unordered_map>
#include <utility>

#include <Eigen/Eigenvalues>

namespace percept::tabletop {
namespace {

bool IsComponentRole(PointRole r) {
  return r == PointRole::kOutside || r == PointRole::kNear || r == PointRole::kShadow;
}

int RoleOrder(PointRole r) { return r == PointRole::kOutside ? 0 : r == PointRole::kNear ? 1 : 2; }

class CandidateImage {
 public:
  CandidateImage(const RegionImage& image, const std::vector<uint32_t>& candidate, double gap)
      : image_(image), gap2_(gap * gap) {
    for (uint32_t k = 0; k < candidate.size(); ++k) local_.emplace(candidate[k], k);
  }

  // Calls f(local index of j) for each 4-neighbour j of cloud index i that is
  // in the candidate, has i's role and lies within the gap.
  // Unit normal of cloud index i (PCA over the candidate's points of its
  // role in a 5 x 5 window within 2 gap), zero when fewer than 5.
  Eigen::Vector3f Normal(uint32_t i) const {
    const int x = static_cast<int>(i % image_.width), y = static_cast<int>(i / image_.width);
    const auto& p = *image_.points;
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    Eigen::Matrix3d outer = Eigen::Matrix3d::Zero();
    int n = 0;
    for (int dy = -2; dy <= 2; ++dy) {
      for (int dx = -2; dx <= 2; ++dx) {
        const int nx = x + dx, ny = y + dy;
        if (nx < 0 || ny < 0 || nx >= static_cast<int>(image_.width) ||
            ny >= static_cast<int>(image_.height))
          continue;
        const uint32_t j = static_cast<uint32_t>(ny) * image_.width + static_cast<uint32_t>(nx);
        if (!local_.count(j) || (*image_.roles)[j] != (*image_.roles)[i]) continue;
        if ((p[i] - p[j]).squaredNorm() > 4 * gap2_) continue;
        const Eigen::Vector3d q = p[j].cast<double>();
        sum += q;
        outer += q * q.transpose();
        ++n;
      }
    }
    if (n < 5) return Eigen::Vector3f::Zero();
    const Eigen::Vector3d mean = sum / n;
    const Eigen::Matrix3d cov = outer / n - mean * mean.transpose();
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov);
    return eig.eigenvectors().col(0).cast<float>().normalized();
  }

  template <typename F>
  void ForNeighbours(uint32_t i, F&& f) const {
    const uint32_t x = i % image_.width, y = i / image_.width;
    const auto visit = [&](uint32_t j) {
      const auto it = local_.find(j);
      if (it == local_.end() || (*image_.roles)[j] != (*image_.roles)[i]) return;
      if (((*image_.points)[i] - (*image_.points)[j]).squaredNorm() > gap2_) return;
      f(it->second);
    };
    if (x > 0) visit(i - 1);
    if (x + 1 < image_.width) visit(i + 1);
    if (y > 0) visit(i - image_.width);
    if (y + 1 < image_.height) visit(i + image_.width);
  }

 private:
  const RegionImage& image_;
  double gap2_;
  std::unordered_map<uint32_t, uint32_t> local_;  // Cloud index -> position in candidate.
};

}  // namespace

std::vector<Component> RegionComponents(const RegionImage& image,
                                        const std::vector<uint32_t>& candidate,
                                        const PartOptions& o, std::vector<uint32_t>* rest) {
  const CandidateImage cand(image, candidate, o.gap);
  const int min_points = o.min_points;
  const auto& roles = *image.roles;
  const auto& region = *image.region;
  std::vector<Eigen::Vector3f> normal;
  const float min_cos = static_cast<float>(std::cos(o.smooth_deg * M_PI / 180.0));
  if (o.smooth_deg > 0) {
    normal.reserve(candidate.size());
    for (uint32_t i : candidate) normal.push_back(cand.Normal(i));
  }
  // Same part: same region (by_region) and smooth (smooth_deg), roles and
  // gap checked by ForNeighbours. Points without a normal join freely.
  const auto same_part = [&](uint32_t a, uint32_t b) {
    if (o.by_region && region[candidate[a]] != region[candidate[b]]) return false;
    if (normal.empty() || normal[a].squaredNorm() == 0 || normal[b].squaredNorm() == 0) return true;
    return std::abs(normal[a].dot(normal[b])) >= min_cos;
  };
  // Parts: connected points of one role and one region.
  std::vector<int32_t> part(candidate.size(), -1);
  std::vector<std::vector<uint32_t>> parts;  // Positions in candidate.
  for (uint32_t k = 0; k < candidate.size(); ++k) {
    const uint32_t i = candidate[k];
    if (part[k] >= 0 || !IsComponentRole(roles[i]) || (o.by_region && region[i] < 0)) continue;
    const int32_t id = static_cast<int32_t>(parts.size());
    parts.emplace_back();
    std::deque<uint32_t> queue{k};
    part[k] = id;
    while (!queue.empty()) {
      const uint32_t q = queue.front();
      queue.pop_front();
      parts[id].push_back(q);
      cand.ForNeighbours(candidate[q], [&](uint32_t n) {
        if (part[n] >= 0 || !same_part(q, n)) return;
        part[n] = id;
        queue.push_back(n);
      });
    }
  }
  // Components: the large parts; every other point of a component role
  // joins the component its breadth-first fill reaches first.
  std::vector<int32_t> owner(candidate.size(), -1);
  std::vector<std::vector<uint32_t>> members;
  std::deque<uint32_t> queue;
  for (const auto& p : parts) {
    if (static_cast<int>(p.size()) < min_points) continue;
    for (uint32_t q : p) owner[q] = static_cast<int32_t>(members.size()), queue.push_back(q);
    members.emplace_back();
  }
  while (!queue.empty()) {
    const uint32_t q = queue.front();
    queue.pop_front();
    members[owner[q]].push_back(q);
    cand.ForNeighbours(candidate[q], [&](uint32_t n) {
      if (owner[n] >= 0) return;
      owner[n] = owner[q];
      queue.push_back(n);
    });
  }
  std::vector<Component> out;
  for (auto& m : members) {
    Component c;
    c.role = roles[candidate[m.front()]];
    for (uint32_t q : m) c.indices.push_back(candidate[q]);
    std::sort(c.indices.begin(), c.indices.end());
    out.push_back(std::move(c));
  }
  std::stable_sort(out.begin(), out.end(), [](const Component& a, const Component& b) {
    if (RoleOrder(a.role) != RoleOrder(b.role)) return RoleOrder(a.role) < RoleOrder(b.role);
    return a.indices.size() > b.indices.size();
  });
  rest->clear();
  for (uint32_t k = 0; k < candidate.size(); ++k) {
    if (owner[k] < 0) rest->push_back(candidate[k]);
  }
  return out;
}

}  // namespace percept::tabletop
