#include <pcl/console/print.h>
#include <cstdio>
#include <map>
#include "core/kitchen/semantic_map.h"
#include "tests/core/kitchen/sim_kitchens.h"
using namespace percept;
using namespace percept::kitchen;
int main(int argc, char** argv) {
  pcl::console::setVerbosityLevel(pcl::console::L_ALWAYS);
  uint64_t seed = argc > 1 ? atoi(argv[1]) : 1;
  auto scan = testing::SimulateKitchen(seed);
  auto data = *testing::ToTrainingScan(*scan, "x");
  auto lab = *cloud::ReadIntField(scan->cloud, "label");
  MapOptions o;
  auto seg = *Segment(data.points, o);
  {
    std::vector<uint8_t> off(data.points.size(), 0);
    for (auto i : seg.off_plane) off[i] = 1;
    int total = 0, offc = 0; std::map<int,int> planeof;
    for (size_t i = 0; i < lab.size(); ++i) if (lab[i] == 21) { total++; offc += off[i]; planeof[seg.planes.plane_of_point[i]]++; }
    printf("knob points %d, off-plane %d; planes:", total, offc);
    for (auto [p, n] : planeof) printf(" %d:%d", p, n);
    printf("\n");
    for (auto& f : scan->scene.fixtures) if (f.kind == sim::Fixture::Kind::kKnob) printf("knob at %.3f %.3f %.3f\n", f.position.x(), f.position.y(), f.position.z());
  }
  for (size_t r = 0; r < seg.regions.size(); ++r) {
    int c = MajorityClass(seg.regions[r], data.classes);
    if (c < 4 || c > 7) continue;
    {
      int k = 0; auto& g = seg.geometry[r]; auto& f = seg.regions[r];
      for (auto i : seg.off_plane) { if (lab[i] != 21) continue; auto& p = data.points[i]; float off = f.normal.dot(p) + f.d; float a = g.u.dot(p), b = g.v.dot(p);
        if (off > 0.012 && off < 0.08 && a > g.u_min - 0.01 && a < g.u_max + 0.01 && b > g.v_min - 0.01 && b < g.v_max+0.01) k++; }
      if (k) printf("  region %zu knob candidates %d (v %.3f..%.3f)\n", r, k, g.v_min, g.v_max);
    }
    auto fx = FindFixtures(data.points, seg.off_plane, seg.regions[r], seg.geometry[r], r, o.fixtures);
    printf("plane %d n=(%.2f %.2f) d=%.3f region %zu %s pts=%zu W=%.2f H=%.2f fixtures=%zu\n", seg.regions[r].plane, seg.regions[r].normal.x(), seg.regions[r].normal.y(), seg.regions[r].d, r, MapClasses()[c].c_str(), seg.regions[r].points.size(), seg.geometry[r].Width(), seg.geometry[r].Height(), fx.size());
    for (auto& f : fx) {
      std::map<int,int> h; for (auto i : f.points) h[lab[i]]++;
      printf("   %s size=%.3f err=%.4f n=%zu :", f.kind == DetectedFixture::Kind::kHandle ? "handle" : "knob", f.size, f.error, f.points.size());
      for (auto [l, n] : h) printf(" %d:%d", l, n);
      printf("\n");
    }
  }
}
