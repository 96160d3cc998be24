# core/localize: object localization in laser scans (cascade paper):
# rendering, Haar features, cascade training and detection, OpenCV cascade
# XML, ICP, neural gas and match quality. PCL only inside icp.cc.
target_sources(percept_core PRIVATE render.cc haar.cc cascade.cc detect.cc icp.cc neural_gas.cc
               match_quality.cc
               samples.cc localizer.cc opencv_xml.cc training.cc params.cc model_proto.cc)
find_package(OpenCV REQUIRED COMPONENTS core imgproc objdetect)
target_link_libraries(percept_core PRIVATE opencv_objdetect)
