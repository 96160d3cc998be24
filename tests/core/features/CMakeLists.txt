# tests of core/features
percept_add_test(features_test point_features_test.cc)
