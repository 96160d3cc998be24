#include <cstdio>
#include <map>
#include "core/kitchen/planes.h"
#include "core/kitchen/regions.h"
#include <chrono>
#include "tests/core/kitchen/sim_kitchens.h"
using namespace percept;
int main(int argc, char** argv) {
  uint64_t seed = argc > 1 ? atoi(argv[1]) : 1;
  double step = argc > 2 ? atof(argv[2]) : 0.14;
  auto sim = kitchen::testing::SimulateKitchen(seed, step);
  if (!sim.ok()) { printf("%s\n", sim.status().ToString().c_str()); return 1; }
  auto pts = *cloud::ReadPoints(sim->cloud);
  auto lab = *cloud::ReadIntField(sim->cloud, "label");
  printf("points %zu\n", pts.size());
  kitchen::PlaneOptions o;
  auto d = kitchen::DecomposePlanes(pts, o);
  if (!d.ok()) { printf("%s\n", d.status().ToString().c_str()); return 1; }
  printf("multi-lod %.3f s, %zu planes, %d it\n", d->seconds, d->planes.size(), d->iterations);
  for (auto& p : d->planes) {
    std::map<int,int> h; for (auto i : p.inliers) h[lab[i]]++;
    printf("  %s n=(%.3f %.3f %.3f) d=%.3f pts=%zu :", p.orientation == kitchen::Orientation::kHorizontal ? "H" : "V", p.normal.x(), p.normal.y(), p.normal.z(), p.d, p.inliers.size());
    for (auto [l, c] : h) printf(" %d:%d", l, c);
    printf("\n");
  }
  for (size_t pi = 0; pi < d->planes.size(); ++pi) {
    auto& pl = d->planes[pi];
    if (pl.inliers.size() < 20000 || pl.orientation != kitchen::Orientation::kVertical) continue;
    std::map<int,int> h; int c = 0;
    for (size_t i = 0; i < pts.size(); ++i) { if (!pts[i].allFinite() || d->plane_of_point[i]==(int)pi) continue; float dd = pl.Distance(pts[i]); if (dd < -0.012 && dd > -0.05) { c++; h[lab[i]]++; } }
    printf("plane %zu stoppers %d:", pi, c); for (auto [l,n]:h) printf(" %d:%d", l, n); printf("\n");
  }
  auto t0 = std::chrono::steady_clock::now();
  kitchen::RegionStats st;
  auto regs = kitchen::GrowRegions(pts, *d, {}, {}, &st);
  printf("regions %.3f s: %zu (grown %d bad %d small %d)\n", std::chrono::duration<double>(std::chrono::steady_clock::now()-t0).count(), regs->size(), st.grown, st.removed_bad, st.removed_small);
  auto inst = *cloud::ReadIntField(sim->cloud, "instance");
  for (auto& r : *regs) {
    std::map<int,int> h; for (auto i : r.points) h[inst[i]]++;
    int best=0, bi=0; for (auto [k,c]:h) if (c>best) {best=c; bi=k;}
    printf("  plane %d %s pts=%zu bnd=%zu inst=%d purity=%.2f label=%d\n", r.plane, r.orientation == kitchen::Orientation::kHorizontal ? "H" : "V", r.points.size(), r.boundary.size(), bi, double(best)/r.points.size(), lab[r.points[0]]);
  }
  if (argc > 3) {
    auto r = kitchen::DecomposePlanesRansac(pts, o);
    printf("ransac %.3f s, %zu planes\n", r->seconds, r->planes.size());
    auto m = kitchen::MatchPlanes(*d, *r, 5000); auto m2 = kitchen::MatchPlanes(*r, *d, 5000);
    printf("match lod->ransac %d/%d ransac->lod %d/%d\n", m.matched, m.compared, m2.matched, m2.compared);
  }
}
