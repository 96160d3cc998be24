target_sources(percept_server PRIVATE manifest.cc model_ref.cc model_store.cc)
