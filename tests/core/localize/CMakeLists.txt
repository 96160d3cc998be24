# tests of core/localize: rendering, Haar features, boosting, cascades,
# ICP, neural gas and match quality (cascade paper).
percept_add_test(localize_test features_test.cc boosting_test.cc matching_test.cc render_test.cc
                 opencv_test.cc localizer_test.cc detect_test.cc)
