foreach(dir cloud features pointwise eval learn amn completion sim bln tabletop kitchen)
  add_subdirectory(${dir})
endforeach()
