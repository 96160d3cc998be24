# tests of core/rgbd: frames, hole filling, superpixels, vocabularies, LP
# inference (against exhaustive search), the geometric baseline and the MRF
# (simulated rooms; mOSD when PERCEPT_SHARED_DATA is set).
percept_add_test(rgbd_test frame_test.cc lp_inference_test.cc superpixels_test.cc)
percept_add_test(rgbd_sim_test geometric_test.cc mrf_test.cc)
