target_sources(percept_core PRIVATE job_context.cc parallel.cc)
