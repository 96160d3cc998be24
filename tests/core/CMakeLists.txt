foreach(dir cloud features pointwise eval learn amn completion sim bln tabletop localize)
  add_subdirectory(${dir})
endforeach()
