target_sources(percept_core PRIVATE confusion.cc surface_distance.cc)
