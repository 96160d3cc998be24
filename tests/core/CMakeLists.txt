foreach(dir cloud features pointwise eval learn amn completion sim bln tabletop)
  add_subdirectory(${dir})
endforeach()
