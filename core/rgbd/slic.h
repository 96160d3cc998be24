// The SLIC clustering kernel behind Oversegment (superpixels.h): k-means
// over per-pixel feature vectors with a spatial term, seeded on a grid of
// step S (each seed moved to the lowest colour gradient of its 3 x 3
// neighbourhood, as in Achanta et al.), each cluster competing only for
// the pixels of its search neighbourhood, then connectivity enforced
// (pieces smaller than min_pixels join the neighbour met first in raster
// order). Written here because OpenCV contrib's SuperpixelSLIC neither
// searches a 3D neighbourhood nor fits the 0.5 s frame budget (it spent
// ~25 ms per iteration on 640 x 480 x 4 channels; this kernel ~3 ms).
//
// The distance of pixel p to cluster k is
//   D^2 = sum_c (f_p,c - f_k,c)^2 + pixel_weight * ((u_p - u_k)^2 + (v_p - v_k)^2),
// so with f = [L, a, b, (m / S) z s] and pixel_weight = (m / S)^2 it is
// equation (1) of the rgbd-mrf paper. Search neighbourhood: the paper's
// 2S x 2S image window around the cluster centre, or (search_radius > 0,
// section V's "search in the full 3D neighbourhood") the clusters whose 3D
// centre lies within search_radius metres of the pixel's point, whatever
// their image distance.
#pragma once

#include <opencv2/core.hpp>

namespace percept::rgbd {

struct SlicKernelOptions {
  int step = 15;             // S, pixels.
  double pixel_weight = 0;   // Weight of the squared image distance.
  int iterations = 10;       // Assignment + update rounds.
  int min_pixels = 56;       // Connectivity: smaller pieces are absorbed; 0 keeps all.
  double search_radius = 0;  // Metres; 0: the 2S x 2S image window.
};

// features: CV_32FC(C), C in 1..8; points: CV_32FC3 (metres, every pixel
// finite; used by the 3D search only, may be empty otherwise). Returns
// CV_32SC1 labels 0..count-1 (each label one 4-connected piece) and sets
// *count. Runs on all threads of cv::parallel_for_.
cv::Mat SlicCluster(const cv::Mat& features, const cv::Mat& points,
                    const SlicKernelOptions& options, int* count);

}  // namespace percept::rgbd
