# tests of core/sim: meshes, ray casting, sensor noise and artefacts, the
# scene library's ground truth, the capture folder. Registered with the
# prefix "sim." so that `ctest -R sim` selects them.
add_executable(sim_test mesh_test.cc ray_caster_test.cc laser_test.cc tof_test.cc kinect_test.cc
               scenes_test.cc sim_test_util.cc)
target_link_libraries(sim_test PRIVATE percept_core percept_warnings GTest::gtest GTest::gtest_main)
gtest_discover_tests(sim_test TEST_PREFIX "sim." DISCOVERY_TIMEOUT 60)
