foreach(dir cloud features pointwise eval learn amn completion sim bln tabletop rgbd kitchen localize)
  add_subdirectory(${dir})
endforeach()
