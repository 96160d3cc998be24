target_sources(percept_server PRIVATE job_manager.cc training.cc)
