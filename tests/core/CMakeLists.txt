foreach(dir cloud features pointwise eval learn amn sim)
  add_subdirectory(${dir})
endforeach()
