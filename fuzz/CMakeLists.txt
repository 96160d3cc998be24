# libFuzzer targets (clang, -DPERCEPT_FUZZ=ON; fuzz/run.sh builds and runs
# them). Every target links libFuzzer and ASan; the whole tree is built with
# coverage instrumentation by the top-level CMakeLists when PERCEPT_FUZZ is on.
foreach(target cloud_readers cloud_proto model_load)
  add_executable(fuzz_${target} ${target}_fuzz.cc)
  target_link_libraries(fuzz_${target} PRIVATE percept_server percept_core)
  target_link_options(fuzz_${target} PRIVATE -fsanitize=fuzzer,address,undefined)
  set_target_properties(fuzz_${target} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/fuzz)
endforeach()
