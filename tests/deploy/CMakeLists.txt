# deploy/ checked: manifests parse and agree with perceptd's flags and ports.
find_package(Python3 REQUIRED COMPONENTS Interpreter)
add_test(NAME deploy_manifests_test
         COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/manifests_test.py
                 $<TARGET_FILE:perceptd>)
set_tests_properties(deploy_manifests_test PROPERTIES TIMEOUT 60)
