target_sources(percept_core PRIVATE completion.cc entities.cc free_space.cc hole_filling.cc matching.cc mesh.cc mixed_pixels.cc
               shape.cc)
# Marching cubes on the Gaussian grid (mesh.cc): VTK, installed with PCL.
find_package(VTK REQUIRED COMPONENTS CommonCore CommonDataModel FiltersCore)
target_link_libraries(percept_core PRIVATE VTK::CommonCore VTK::CommonDataModel VTK::FiltersCore)
