# libpercept_core: all perception, no gRPC. Each concept folder adds its
# sources with target_sources(percept_core PRIVATE ...).
add_library(percept_core STATIC)
target_include_directories(percept_core PUBLIC ${PERCEPT_SOURCE_ROOT})
target_include_directories(percept_core SYSTEM PUBLIC ${PCL_INCLUDE_DIRS} ${OpenCV_INCLUDE_DIRS})
target_link_libraries(percept_core
  PUBLIC percept_proto absl::status absl::statusor absl::strings Eigen3::Eigen
         nlohmann_json::nlohmann_json Threads::Threads
  PRIVATE percept_warnings ${PCL_LIBRARIES} ${OpenCV_LIBS} ${DLIB_LIBRARY} spdlog::spdlog)

foreach(dir base cloud features pointwise eval sim learn amn completion bln tabletop rgbd kitchen localize)
  add_subdirectory(${dir})
endforeach()
