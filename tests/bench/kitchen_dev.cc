#include <pcl/console/print.h>
#include <cstdio>
#include "core/cloud/io.h"
#include "core/kitchen/planes.h"
using namespace percept;
int main(int argc, char** argv) {
  pcl::console::setVerbosityLevel(pcl::console::L_ALWAYS);
  for (int a = 1; a < argc; ++a) {
    auto c = cloud::ReadCloud(argv[a]);
    auto p = *cloud::ReadPoints(*c);
    Eigen::AlignedBox3f b; for (auto& q : p) if (q.allFinite()) b.extend(q);
    printf("%s %zu pts min %.2f %.2f %.2f max %.2f %.2f %.2f\n", argv[a], p.size(), b.min().x(), b.min().y(), b.min().z(), b.max().x(), b.max().y(), b.max().z());
    kitchen::PlaneOptions o; o.orientation_tolerance_deg = 44; o.min_plane_points = 500;
    auto d = kitchen::DecomposePlanes(p, o);
    if (!d.ok()) { printf("%s\n", d.status().ToString().c_str()); continue; }
    for (size_t k = 0; k < d->planes.size() && k < 6; ++k) printf("  plane %zu %s pts=%zu d=%.2f\n", k, d->planes[k].orientation == kitchen::Orientation::kHorizontal ? "H" : "V", d->planes[k].inliers.size(), d->planes[k].d);
  }
}
