target_sources(percept_server PRIVATE data_roots.cc durable_file.cc sha256.cc status.cc worker_pool.cc)
