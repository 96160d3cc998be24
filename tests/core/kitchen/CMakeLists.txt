# tests of core/kitchen: localized sampling (equation 3), planar
# decomposition and region growing, CRF learning and inference, fixtures,
# hinges and the map pipeline on synthetic clouds.
percept_add_test(kitchen_test planes_test.cc crf_test.cc map_test.cc world_frame_test.cc)
