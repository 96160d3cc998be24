target_sources(percept_core PRIVATE adjusted_rand.cc confusion.cc surface_distance.cc)
