# tests of core/tabletop: segmentation (synthetic and mOSD), features, the categorizer
percept_add_test(tabletop_test segmentation_test.cc categorizer_test.cc scoring_test.cc
                 components_test.cc)
percept_add_test(tabletop_mosd_test mosd_test.cc)
