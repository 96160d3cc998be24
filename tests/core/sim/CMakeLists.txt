# tests of core/sim: meshes, ray casting, sensor noise and artefacts, the
# scene library's ground truth, the capture folder
percept_add_test(sim_test mesh_test.cc ray_caster_test.cc laser_test.cc tof_test.cc kinect_test.cc
                 scenes_test.cc sim_test_util.cc)
