# core/sim: the demo street, and the virtual sensors over Embree with the
# randomized scene library (Embree stays inside ray_caster.cc).
target_sources(percept_core PRIVATE
  demo_scene.cc
  mesh.cc scene.cc ray_caster.cc params.cc sensor_util.cc camera.cc
  laser.cc tof.cc kinect.cc
  scene_builder.cc scene_library.cc scene_facade.cc scene_tabletop.cc scene_room.cc
  scene_kitchen.cc scene_localization.cc
  simulate.cc)
target_link_libraries(percept_core PRIVATE embree)
