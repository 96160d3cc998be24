target_sources(percept_server PRIVATE upload_store.cc)
