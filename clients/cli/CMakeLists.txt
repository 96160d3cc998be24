# percept: the reference client of perceptd and its local tools.

# The cloud renderer, a library of its own so that tests can call it.
add_library(percept_render STATIC render.cc classes.cc)
target_link_libraries(percept_render PUBLIC percept_core ${OpenCV_LIBS} PRIVATE percept_warnings)

add_executable(percept main.cc rpc.cc output.cc progress.cc models_command.cc train_command.cc
               label_command.cc local_command.cc sim_command.cc)
target_link_libraries(percept PRIVATE percept_render percept_core percept_grpc CLI11::CLI11
                      absl::time absl::str_format percept_warnings)
set_target_properties(percept PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
