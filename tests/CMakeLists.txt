# GoogleTest suites registered with ctest. Tests that need ../shared/data
# read PERCEPT_SHARED_DATA from the environment and skip when it is absent.
include(GoogleTest)

# percept_add_test(NAME SOURCES... [LIBS lib...])
function(percept_add_test name)
  cmake_parse_arguments(T "" "" "LIBS" ${ARGN})
  add_executable(${name} ${T_UNPARSED_ARGUMENTS})
  target_link_libraries(${name} PRIVATE percept_core percept_warnings GTest::gtest GTest::gmock
                        GTest::gtest_main ${T_LIBS})
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60
    PROPERTIES ENVIRONMENT
      "PERCEPT_SHARED_DATA=${PERCEPT_SHARED_DATA}\\;PERCEPT_SOURCE_ROOT=${PERCEPT_SOURCE_ROOT}\\;PERCEPT_BINARY_ROOT=${CMAKE_BINARY_DIR}")
endfunction()

add_subdirectory(core)
add_subdirectory(server)
add_subdirectory(integration)
add_subdirectory(deploy)
add_subdirectory(bench)
