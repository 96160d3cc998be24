# tests of core/completion: entities, meshes, sub-classes and matching
percept_add_test(completion_test completion_test.cc hole_filling_test.cc matching_test.cc
                 free_space_test.cc mixed_pixels_test.cc
                 parallel_test.cc)
