target_sources(percept_core PRIVATE amn.cc forest.cc network.cc reduction.cc)
# The node classifier is trained with OpenCV's ml::RTrees.
find_package(OpenCV REQUIRED COMPONENTS ml)
target_link_libraries(percept_core PRIVATE opencv_ml)
