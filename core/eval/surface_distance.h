// Distances between sampled surfaces, for scoring completed shapes (amn
// paper, section 4; the completion issue's acceptance): the share of one
// point set within a distance of another, and the Chamfer distance.
#pragma once

#include <memory>

#include "core/cloud/point_cloud.h"

namespace percept::eval {

// A point set prepared for nearest-neighbour queries (a kd-tree).
class NearestPoints {
 public:
  explicit NearestPoints(const cloud::Points& points);
  ~NearestPoints();
  // Distance from p to the nearest point; infinity for an empty set.
  double Distance(const Eigen::Vector3f& p) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Share of `from` that lies within `limit` metres of `to`, in [0, 1]; 0
// when `from` is empty.
double ShareWithin(const cloud::Points& from, const cloud::Points& to, double limit);

// Symmetric Chamfer distance: the mean of the two mean nearest-neighbour
// distances (metres); infinity when either set is empty.
double ChamferDistance(const cloud::Points& a, const cloud::Points& b);

}  // namespace percept::eval
