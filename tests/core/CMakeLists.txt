foreach(dir cloud features pointwise eval learn amn completion sim)
  add_subdirectory(${dir})
endforeach()
