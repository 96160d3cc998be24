#include "core/rgbd/slic.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <unordered_map>
#include <vector>

#include <opencv2/core/utility.hpp>

namespace percept::rgbd {
namespace {

template <int C>
struct Cluster {
  std::array<float, C> f{};
  float u = 0, v = 0;
  cv::Vec3f point{0, 0, 0};
};

// Rows split into stripes for cv::parallel_for_; per-stripe accumulators are reduced after.
int Stripes(int rows) { return std::max(1, std::min(rows, 4 * cv::getNumThreads())); }

template <int C>
std::vector<Cluster<C>> Seeds(const cv::Mat& features, const cv::Mat& points, int step) {
  const int w = features.cols, h = features.rows;
  const int nx = std::max(1, static_cast<int>(std::lround(static_cast<double>(w) / step)));
  const int ny = std::max(1, static_cast<int>(std::lround(static_cast<double>(h) / step)));
  const double sx = static_cast<double>(w) / nx, sy = static_cast<double>(h) / ny;
  // Colour gradient |f(u+1) - f(u-1)|^2 + |f(v+1) - f(v-1)|^2 over the first three channels.
  auto gradient = [&](int u, int v) {
    const float* l = features.ptr<float>(v) + (u - 1) * C;
    const float* r = features.ptr<float>(v) + (u + 1) * C;
    const float* t = features.ptr<float>(v - 1) + u * C;
    const float* b = features.ptr<float>(v + 1) + u * C;
    float g = 0;
    for (int c = 0; c < std::min(C, 3); ++c) {
      g += (r[c] - l[c]) * (r[c] - l[c]) + (b[c] - t[c]) * (b[c] - t[c]);
    }
    return g;
  };
  std::vector<Cluster<C>> clusters;
  clusters.reserve(static_cast<size_t>(nx) * ny);
  for (int j = 0; j < ny; ++j) {
    for (int i = 0; i < nx; ++i) {
      int u = std::min(w - 1, static_cast<int>(sx * (i + 0.5)));
      int v = std::min(h - 1, static_cast<int>(sy * (j + 0.5)));
      if (u >= 2 && v >= 2 && u + 2 < w && v + 2 < h) {
        int bu = u, bv = v;
        float best = std::numeric_limits<float>::max();
        for (int dv = -1; dv <= 1; ++dv) {
          for (int du = -1; du <= 1; ++du) {
            const float g = gradient(u + du, v + dv);
            if (g < best) best = g, bu = u + du, bv = v + dv;
          }
        }
        u = bu, v = bv;
      }
      Cluster<C> k;
      const float* f = features.ptr<float>(v) + u * C;
      std::copy(f, f + C, k.f.begin());
      k.u = static_cast<float>(u);
      k.v = static_cast<float>(v);
      if (!points.empty()) k.point = points.at<cv::Vec3f>(v, u);
      clusters.push_back(k);
    }
  }
  return clusters;
}

template <int C>
float Distance(const float* f, const Cluster<C>& k, float du, float dv, float pixel_weight) {
  float d = pixel_weight * (du * du + dv * dv);
  for (int c = 0; c < C; ++c) {
    const float e = f[c] - k.f[c];
    d += e * e;
  }
  return d;
}

// Candidate lists of the image window: clusters bucketed by their centre's
// S x S cell; a cluster within S of a pixel (in u and in v) lies in the
// pixel's cell or one of its 8 neighbours.
struct ImageBuckets {
  int bw = 0, bh = 0, step = 1;
  std::vector<std::vector<int>> cells;
};

template <int C>
ImageBuckets BucketImage(const std::vector<Cluster<C>>& clusters, int w, int h, int step) {
  ImageBuckets b;
  b.step = step;
  b.bw = (w + step - 1) / step;
  b.bh = (h + step - 1) / step;
  b.cells.assign(static_cast<size_t>(b.bw) * b.bh, {});
  for (size_t k = 0; k < clusters.size(); ++k) {
    const int cu = std::clamp(static_cast<int>(clusters[k].u) / step, 0, b.bw - 1);
    const int cv = std::clamp(static_cast<int>(clusters[k].v) / step, 0, b.bh - 1);
    b.cells[static_cast<size_t>(cv) * b.bw + cu].push_back(static_cast<int>(k));
  }
  return b;
}

// Candidate lists of the 3D search: per occupied cell of search_radius
// metres, the clusters of it and of its 26 neighbours.
uint64_t CellKey(int x, int y, int z) {
  return (static_cast<uint64_t>(static_cast<uint32_t>(x) & 0x1fffff) << 42) |
         (static_cast<uint64_t>(static_cast<uint32_t>(y) & 0x1fffff) << 21) |
         (static_cast<uint64_t>(static_cast<uint32_t>(z) & 0x1fffff));
}

template <int C>
std::unordered_map<uint64_t, std::vector<int>> Bucket3d(const std::vector<Cluster<C>>& clusters,
                                                        float radius) {
  std::unordered_map<uint64_t, std::vector<int>> cells;
  for (size_t k = 0; k < clusters.size(); ++k) {
    const cv::Vec3f& p = clusters[k].point;
    const int x = static_cast<int>(std::floor(p[0] / radius));
    const int y = static_cast<int>(std::floor(p[1] / radius));
    const int z = static_cast<int>(std::floor(p[2] / radius));
    for (int dz = -1; dz <= 1; ++dz)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx)
          cells[CellKey(x + dx, y + dy, z + dz)].push_back(static_cast<int>(k));
  }
  return cells;
}

template <int C>
void Assign(const cv::Mat& features, const std::vector<cv::Mat>& planes, const cv::Mat& points,
            const std::vector<Cluster<C>>& clusters, const SlicKernelOptions& o, cv::Mat& labels) {
  const int w = features.cols, h = features.rows;
  const float pw = static_cast<float>(o.pixel_weight);
  const float s = static_cast<float>(o.step);
  if (o.search_radius > 0) {
    const float radius = static_cast<float>(o.search_radius);
    const auto cells = Bucket3d(clusters, radius);
    const float r2 = radius * radius;
    cv::parallel_for_(cv::Range(0, h), [&](const cv::Range& rows) {
      for (int v = rows.start; v < rows.end; ++v) {
        const float* f = features.ptr<float>(v);
        const cv::Vec3f* p = points.ptr<cv::Vec3f>(v);
        int* l = labels.ptr<int>(v);
        uint64_t last_key = ~uint64_t{0};
        const std::vector<int>* list = nullptr;
        for (int u = 0; u < w; ++u, f += C) {
          const uint64_t key = CellKey(static_cast<int>(std::floor(p[u][0] / radius)),
                                       static_cast<int>(std::floor(p[u][1] / radius)),
                                       static_cast<int>(std::floor(p[u][2] / radius)));
          if (key != last_key) {
            const auto it = cells.find(key);
            list = it == cells.end() ? nullptr : &it->second;
            last_key = key;
          }
          if (!list) continue;
          float best = std::numeric_limits<float>::max();
          for (int k : *list) {
            const cv::Vec3f d = p[u] - clusters[k].point;
            if (d.dot(d) > r2) continue;
            const float dist =
                Distance<C>(f, clusters[k], u - clusters[k].u, v - clusters[k].v, pw);
            if (dist < best) best = dist, l[u] = k;
          }
        }
      }
    });
    return;
  }
  // Per image row and S-wide column block: the candidates of the 3 x 3
  // buckets within S rows, each over the columns of the block within S of
  // its centre; the inner loop runs over contiguous pixels of channel planes.
  const ImageBuckets b = BucketImage(clusters, w, h, o.step);
  cv::parallel_for_(cv::Range(0, h), [&](const cv::Range& rows) {
    std::vector<float> best(w);
    std::array<const float*, C> plane;
    for (int v = rows.start; v < rows.end; ++v) {
      for (int c = 0; c < C; ++c) plane[c] = planes[c].ptr<float>(v);
      int* l = labels.ptr<int>(v);
      std::fill(best.begin(), best.end(), std::numeric_limits<float>::max());
      const int cv0 = std::max(0, v / o.step - 1), cv1 = std::min(b.bh - 1, v / o.step + 1);
      for (int cu = 0; cu < b.bw; ++cu) {
        const int u0 = cu * o.step, u1 = std::min(w, u0 + o.step);
        for (int bv = cv0; bv <= cv1; ++bv) {
          for (int bu = std::max(0, cu - 1); bu <= std::min(b.bw - 1, cu + 1); ++bu) {
            for (int k : b.cells[static_cast<size_t>(bv) * b.bw + bu]) {
              const Cluster<C>& cl = clusters[k];
              const float dv = v - cl.v;
              if (std::abs(dv) > s) continue;
              const int a = std::max(u0, static_cast<int>(std::ceil(cl.u - s)));
              const int e = std::min(u1, static_cast<int>(std::floor(cl.u + s)) + 1);
              const float base = pw * dv * dv;
              for (int u = a; u < e; ++u) {
                const float du = u - cl.u;
                float d = base + pw * du * du;
                for (int c = 0; c < C; ++c) {
                  const float x = plane[c][u] - cl.f[c];
                  d += x * x;
                }
                if (d < best[u]) best[u] = d, l[u] = k;
              }
            }
          }
        }
      }
    }
  });
}

// New centres: the means of the assigned pixels (a cluster without pixels keeps its centre).
template <int C>
void Update(const cv::Mat& features, const cv::Mat& points, const cv::Mat& labels,
            std::vector<Cluster<C>>& clusters) {
  const int w = features.cols, h = features.rows, k = static_cast<int>(clusters.size());
  const int stripes = Stripes(h);
  constexpr int kSums = C + 6;  // Features, u, v, x, y, z, count.
  std::vector<std::vector<double>> sums(stripes,
                                        std::vector<double>(static_cast<size_t>(k) * kSums));
  const bool with_points = !points.empty();
  cv::parallel_for_(cv::Range(0, stripes), [&](const cv::Range& range) {
    for (int s = range.start; s < range.end; ++s) {
      double* acc = sums[s].data();
      for (int v = h * s / stripes; v < h * (s + 1) / stripes; ++v) {
        const float* f = features.ptr<float>(v);
        const int* l = labels.ptr<int>(v);
        const cv::Vec3f* p = with_points ? points.ptr<cv::Vec3f>(v) : nullptr;
        for (int u = 0; u < w; ++u, f += C) {
          double* a = acc + static_cast<size_t>(l[u]) * kSums;
          for (int c = 0; c < C; ++c) a[c] += f[c];
          a[C] += u;
          a[C + 1] += v;
          if (p) a[C + 2] += p[u][0], a[C + 3] += p[u][1], a[C + 4] += p[u][2];
          a[C + 5] += 1;
        }
      }
    }
  });
  for (int j = 0; j < k; ++j) {
    std::array<double, kSums> t{};
    for (int s = 0; s < stripes; ++s) {
      for (int c = 0; c < kSums; ++c) t[c] += sums[s][static_cast<size_t>(j) * kSums + c];
    }
    const double n = t[C + 5];
    if (n == 0) continue;
    Cluster<C>& cl = clusters[j];
    for (int c = 0; c < C; ++c) cl.f[c] = static_cast<float>(t[c] / n);
    cl.u = static_cast<float>(t[C] / n);
    cl.v = static_cast<float>(t[C + 1] / n);
    if (with_points) {
      cl.point = cv::Vec3f(static_cast<float>(t[C + 2] / n), static_cast<float>(t[C + 3] / n),
                           static_cast<float>(t[C + 4] / n));
    }
  }
}

// 4-connected pieces relabeled 0..count-1; pieces under min_pixels take the
// label of the piece touching their first pixel from the left or above.
cv::Mat EnforceConnectivity(const cv::Mat& labels, int min_pixels, int* count) {
  const int w = labels.cols, h = labels.rows;
  cv::Mat out(labels.size(), CV_32S, cv::Scalar(-1));
  const int* in = labels.ptr<int>(0);
  int* lab = out.ptr<int>(0);
  std::vector<int> piece;
  piece.reserve(4096);
  int next = 0;
  const int du[4] = {-1, 0, 1, 0}, dv[4] = {0, -1, 0, 1};
  for (int start = 0; start < w * h; ++start) {
    if (lab[start] >= 0) continue;
    const int su = start % w, sv = start / w;
    int adjacent = -1;
    for (int e = 0; e < 4 && adjacent < 0; ++e) {
      const int uu = su + du[e], vv = sv + dv[e];
      if (uu >= 0 && vv >= 0 && uu < w && vv < h && lab[vv * w + uu] >= 0) {
        adjacent = lab[vv * w + uu];
      }
    }
    piece.clear();
    piece.push_back(start);
    lab[start] = next;
    for (size_t q = 0; q < piece.size(); ++q) {
      const int i = piece[q], u = i % w, v = i / w;
      for (int e = 0; e < 4; ++e) {
        const int uu = u + du[e], vv = v + dv[e];
        if (uu < 0 || vv < 0 || uu >= w || vv >= h) continue;
        const int j = vv * w + uu;
        if (lab[j] < 0 && in[j] == in[start]) {
          lab[j] = next;
          piece.push_back(j);
        }
      }
    }
    if (static_cast<int>(piece.size()) < min_pixels && adjacent >= 0) {
      for (int i : piece) lab[i] = adjacent;
    } else {
      ++next;
    }
  }
  *count = next;
  return out;
}

template <int C>
cv::Mat RunSlic(const cv::Mat& features, const cv::Mat& points, const SlicKernelOptions& o,
                int* count) {
  const cv::Mat f = features.isContinuous() ? features : features.clone();
  std::vector<Cluster<C>> clusters = Seeds<C>(f, points, o.step);
  // Start from the seed grid so that pixels no cluster reaches keep a label.
  cv::Mat labels(f.size(), CV_32S);
  const int nx = std::max(1, static_cast<int>(std::lround(static_cast<double>(f.cols) / o.step)));
  const int ny = std::max(1, static_cast<int>(std::lround(static_cast<double>(f.rows) / o.step)));
  for (int v = 0; v < f.rows; ++v) {
    int* l = labels.ptr<int>(v);
    const int j = std::min(ny - 1, v * ny / f.rows);
    for (int u = 0; u < f.cols; ++u) l[u] = j * nx + std::min(nx - 1, u * nx / f.cols);
  }
  std::vector<cv::Mat> planes;
  cv::split(f, planes);
  for (int it = 0; it < o.iterations; ++it) {
    Assign<C>(f, planes, points, clusters, o, labels);
    Update<C>(f, points, labels, clusters);
  }
  return EnforceConnectivity(labels, o.min_pixels, count);
}

}  // namespace

cv::Mat SlicCluster(const cv::Mat& features, const cv::Mat& points, const SlicKernelOptions& o,
                    int* count) {
  CV_Assert(features.depth() == CV_32F && features.channels() >= 1 && features.channels() <= 8);
  CV_Assert(o.search_radius <= 0 ||
            (points.type() == CV_32FC3 && points.size() == features.size()));
  switch (features.channels()) {
    case 1:
      return RunSlic<1>(features, points, o, count);
    case 2:
      return RunSlic<2>(features, points, o, count);
    case 3:
      return RunSlic<3>(features, points, o, count);
    case 4:
      return RunSlic<4>(features, points, o, count);
    case 5:
      return RunSlic<5>(features, points, o, count);
    case 6:
      return RunSlic<6>(features, points, o, count);
    case 7:
      return RunSlic<7>(features, points, o, count);
    default:
      return RunSlic<8>(features, points, o, count);
  }
}

}  // namespace percept::rgbd
