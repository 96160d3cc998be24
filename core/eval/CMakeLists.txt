target_sources(percept_core PRIVATE confusion.cc)
