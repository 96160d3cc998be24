target_sources(percept_server PRIVATE call.cc complete.cc categorize.cc jobs.cc label.cc models.cc localize.cc service.cc transfer.cc upload.cc)
target_link_libraries(percept_server PRIVATE opencv_imgproc)  # Label: colour + depth images.
