# Integration tests: perceptd on a free loopback port with a temporary model
# store, driven through the percept CLI and the Python client; and the CLI's
# renderer.
percept_add_test(cli_server_test cli_server_test.cc process.cc LIBS ${OpenCV_LIBS})
add_dependencies(cli_server_test percept perceptd)
if(TARGET percept_python_stubs)
  add_dependencies(cli_server_test percept_python_stubs)
endif()

percept_add_test(render_test render_test.cc LIBS percept_render)
