target_sources(percept_server PRIVATE http_endpoint.cc metrics.cc)
