# core/cloud: the PointCloud type, label maps, file readers/writers and the
# wire conversions. PCL is used only inside pcd_ply_io.cc.
target_sources(percept_core PRIVATE
  file_guard.cc
  io.cc
  label_map.cc
  oakland_io.cc
  pcd_ply_io.cc
  point_cloud.cc
  proto_convert.cc
  tdtk_io.cc
  text_scanner.cc)
