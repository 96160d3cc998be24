target_sources(percept_core PRIVATE point_features.cc)
