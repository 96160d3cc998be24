# tests of core/cloud
percept_add_test(cloud_test
  io_test.cc
  label_map_test.cc
  point_cloud_test.cc
  proto_convert_test.cc
  shared_data_test.cc
  test_util.cc)
target_compile_definitions(cloud_test PRIVATE PERCEPT_SOURCE_DIR="${PERCEPT_SOURCE_ROOT}")
