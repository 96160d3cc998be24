# tests of core/amn: reduction, node classifier, graph, the model kind
percept_add_test(amn_test amn_test.cc forest_test.cc network_test.cc reduction_test.cc
                 LIBS opencv_ml)

add_executable(percept_amn_eval_dev ${PERCEPT_SOURCE_ROOT}/tests/bench/amn_eval.cc)
target_link_libraries(percept_amn_eval_dev PRIVATE percept_core percept_warnings)
target_compile_definitions(percept_amn_eval_dev PRIVATE PERCEPT_SOURCE_DIR="${PERCEPT_SOURCE_ROOT}")
