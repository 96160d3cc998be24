# tests of core/amn: reduction, node classifier, graph, the model kind
percept_add_test(amn_test amn_test.cc forest_test.cc network_test.cc reduction_test.cc
                 LIBS opencv_ml)
percept_add_test(amn_oakland_test oakland_test.cc)
target_compile_definitions(amn_oakland_test PRIVATE PERCEPT_SOURCE_DIR="${PERCEPT_SOURCE_ROOT}")

