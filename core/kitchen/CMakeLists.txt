# core/kitchen: semantic 3D object maps of kitchens (kitchen CRF paper):
# multi-LoD planar decomposition, region growing, features, fixtures, the
# two-level CRFs, hinges and the map's export. PCL only inside the .cc files.
target_sources(percept_core PRIVATE crf.cc evaluation.cc features.cc fixtures.cc hinges.cc map_export.cc
               octree.cc planes.cc regions.cc semantic_map.cc sim_kitchens.cc world_frame.cc)
