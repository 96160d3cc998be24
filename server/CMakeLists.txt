# perceptd: the gRPC service. Handlers convert and call core/.
# percept_server holds everything except main() so that tests link it.
find_package(OpenSSL REQUIRED COMPONENTS Crypto SSL)
# The HTTP side port (/metrics, /healthz, /readyz): Debian's cpp-httplib.
find_package(PkgConfig REQUIRED)
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET GLOBAL cpp-httplib)

add_library(percept_server STATIC)
target_link_libraries(percept_server
  PUBLIC percept_core percept_grpc gRPC::grpc++ absl::status absl::statusor spdlog::spdlog
  PRIVATE percept_warnings OpenSSL::Crypto PkgConfig::HTTPLIB gRPC::grpc++_reflection)

add_subdirectory(base)
add_subdirectory(kinds)
add_subdirectory(store)
add_subdirectory(jobs)
add_subdirectory(uploads)
add_subdirectory(metrics)
add_subdirectory(security)
add_subdirectory(handlers)
target_sources(percept_server PRIVATE server.cc)

add_executable(perceptd main.cc)
target_link_libraries(perceptd PRIVATE percept_server percept_warnings CLI11::CLI11)
set_target_properties(perceptd PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
