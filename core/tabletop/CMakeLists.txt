# core/tabletop: table and object segmentation, object features, the
# categorizer (bln paper, sections V-VIII). PCL only inside the .cc files.
# The default model file data/bln/tabletop.bln is compiled in.
set(PERCEPT_BLN_FILE ${PERCEPT_SOURCE_ROOT}/data/bln/tabletop.bln)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${PERCEPT_BLN_FILE})
file(READ ${PERCEPT_BLN_FILE} PERCEPT_BLN_DEFAULT)
configure_file(default_declarations.cc.in ${CMAKE_CURRENT_BINARY_DIR}/default_declarations.cc @ONLY)
target_sources(percept_core PRIVATE amplitude.cc categorizer.cc components.cc features.cc flying_pixels.cc low_confidence.cc
               scoring.cc segmentation.cc ${CMAKE_CURRENT_BINARY_DIR}/default_declarations.cc)
find_package(PCL 1.12 REQUIRED COMPONENTS surface octree)
find_package(OpenCV REQUIRED COMPONENTS ml)
target_link_libraries(percept_core PRIVATE ${PCL_LIBRARIES} opencv_ml)
