target_sources(percept_server PRIVATE credentials.cc token_auth.cc)
