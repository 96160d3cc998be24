target_sources(percept_core PRIVATE declarations.cc discretizer.cc factor.cc network.cc)
# EM discretization uses OpenCV's ml::EM.
find_package(OpenCV REQUIRED COMPONENTS ml)
target_link_libraries(percept_core PRIVATE opencv_ml)
