foreach(dir cloud features pointwise eval)
  add_subdirectory(${dir})
endforeach()
