foreach(dir cloud features pointwise eval learn amn)
  add_subdirectory(${dir})
endforeach()
