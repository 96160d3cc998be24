target_sources(percept_core PRIVATE min_cut.cc alpha_expansion.cc max_margin.cc)
# dlib's headers are configured with DLIB_USE_LAPACK (and BLAS): its
# structural SVM and QP code call LAPACK directly.
find_package(LAPACK REQUIRED)
target_link_libraries(percept_core PRIVATE LAPACK::LAPACK)
