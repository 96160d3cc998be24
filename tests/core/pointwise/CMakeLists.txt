# tests of core/pointwise
percept_add_test(pointwise_test pointwise_test.cc)
percept_add_test(pointwise_oakland_test oakland_test.cc)
target_compile_definitions(pointwise_oakland_test PRIVATE PERCEPT_SOURCE_DIR="${PERCEPT_SOURCE_ROOT}")
