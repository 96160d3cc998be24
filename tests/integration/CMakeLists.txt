# Integration tests: perceptd on a free loopback port with a temporary model
# store, driven through the percept CLI and the Python client; and the CLI's
# renderer.
percept_add_test(cli_server_test cli_server_test.cc process.cc LIBS absl::str_format ${OpenCV_LIBS})
# Where the binaries and sources are, for runs outside ctest; the environment
# (PERCEPT_BINARY_ROOT, PERCEPT_SOURCE_ROOT) overrides them.
target_compile_definitions(cli_server_test PRIVATE PERCEPT_DEFAULT_BINARY_ROOT="${CMAKE_BINARY_DIR}"
                           PERCEPT_DEFAULT_SOURCE_ROOT="${PERCEPT_SOURCE_ROOT}")
add_dependencies(cli_server_test percept perceptd)
if(TARGET percept_python_stubs)
  add_dependencies(cli_server_test percept_python_stubs)
endif()

# Three perceptd sharing a store; one is killed with SIGKILL under load.
percept_add_test(replicas_test replicas_test.cc process.cc LIBS percept_rpc percept_server_test_util)
target_compile_definitions(replicas_test PRIVATE PERCEPT_DEFAULT_BINARY_ROOT="${CMAKE_BINARY_DIR}")
add_dependencies(replicas_test perceptd)

percept_add_test(render_test render_test.cc LIBS percept_render)

# perceptd killed with SIGKILL during training and its model write, restarted.
percept_add_test(crash_restart_test crash_restart_test.cc process.cc
                 LIBS percept_rpc percept_server_test_util)
target_compile_definitions(crash_restart_test PRIVATE
                           PERCEPT_DEFAULT_BINARY_ROOT="${CMAKE_BINARY_DIR}")
add_dependencies(crash_restart_test perceptd)
