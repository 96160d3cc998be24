# percept: the reference client of perceptd and its local tools.

# The cloud renderer, a library of its own so that tests can call it.
add_library(percept_render STATIC render.cc classes.cc)
target_link_libraries(percept_render PUBLIC percept_core ${OpenCV_LIBS} PRIVATE percept_warnings)

# Channels, deadlines, uploads and errors of perceptd's clients, a library
# so that tests and benchmarks talk to perceptd as the CLI does.
find_package(OpenSSL REQUIRED COMPONENTS Crypto)
add_library(percept_rpc STATIC rpc.cc)
target_link_libraries(percept_rpc PUBLIC percept_grpc gRPC::grpc++ absl::status absl::statusor
                      PRIVATE OpenSSL::Crypto percept_warnings)
target_include_directories(percept_rpc PUBLIC ${PERCEPT_SOURCE_ROOT})
# The service config (retries, round-robin) compiled in from the one JSON
# file that the Python client reads too.
set(SERVICE_CONFIG_JSON ${PERCEPT_SOURCE_ROOT}/clients/service_config.json)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${SERVICE_CONFIG_JSON})
file(READ ${SERVICE_CONFIG_JSON} PERCEPT_SERVICE_CONFIG)
configure_file(service_config.h.in ${CMAKE_CURRENT_BINARY_DIR}/gen/clients/cli/service_config.h @ONLY)
target_include_directories(percept_rpc PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/gen)

add_executable(percept main.cc output.cc progress.cc models_command.cc train_command.cc
               label_command.cc complete_command.cc local_command.cc categorize_command.cc sim_command.cc
               rgbd_command.cc map_command.cc localize_command.cc kitchen_command.cc)
target_link_libraries(percept PRIVATE percept_rpc percept_render percept_core percept_grpc
                      CLI11::CLI11 absl::time absl::str_format percept_warnings)
set_target_properties(percept PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
