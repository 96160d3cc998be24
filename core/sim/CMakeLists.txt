target_sources(percept_core PRIVATE demo_scene.cc)
