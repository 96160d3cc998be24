target_sources(percept_server PRIVATE kind.cc pointwise_kind.cc amn_kind.cc bln_kind.cc
               rgbd_kind.cc kitchen_kind.cc cascade_kind.cc)
