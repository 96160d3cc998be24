# core/rgbd: RGB-D semantic segmentation (rgbd-mrf paper): the frame type,
# the geometric baseline (IV-B), hole filling, depth-aware SLIC and the
# region graph (III-A), features and LVQ1 vocabularies (III-E), the MRF
# energy (III-B, III-C) and its LP-relaxation inference with COIN-OR Clp
# (III-D, EPL-2.0). PCL and OpenCV contrib only inside the .cc files.
target_sources(percept_core PRIVATE datasets.cc evaluation.cc features.cc frame.cc geometric.cc hole_filling.cc slic.cc
               lp_inference.cc model_proto.cc mrf.cc params.cc superpixels.cc
               vocabulary.cc)
find_package(PkgConfig REQUIRED)
pkg_check_modules(CLP REQUIRED IMPORTED_TARGET clp)
find_package(OpenCV REQUIRED COMPONENTS features2d ximgproc)
target_link_libraries(percept_core PRIVATE PkgConfig::CLP opencv_features2d opencv_ximgproc)
target_link_libraries(percept_core PRIVATE absl::flat_hash_map)
