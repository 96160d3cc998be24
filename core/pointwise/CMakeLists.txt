target_sources(percept_core PRIVATE pointwise.cc)
# dlib's headers are configured with DLIB_USE_BLAS: its matrix code calls
# cblas_* directly, so whoever includes dlib/optimization.h links BLAS.
find_package(BLAS REQUIRED)
target_link_libraries(percept_core PRIVATE BLAS::BLAS)
