# Benchmarks of the hot paths (Google Benchmark), in-process. Real data from
# $PERCEPT_SHARED_DATA; run e.g.
#   PERCEPT_SHARED_DATA=../shared/data build/tests/bench/percept_bench_pointwise
find_package(benchmark REQUIRED)

add_executable(percept_bench_pointwise pointwise_bench.cc)
target_link_libraries(percept_bench_pointwise PRIVATE percept_core percept_warnings
                      benchmark::benchmark)
target_compile_definitions(percept_bench_pointwise PRIVATE
                           PERCEPT_SOURCE_DIR="${PERCEPT_SOURCE_ROOT}")

add_executable(percept_bench_label_rpc label_rpc_bench.cc)
target_link_libraries(percept_bench_label_rpc PRIVATE percept_server percept_warnings
                      benchmark::benchmark)
target_compile_definitions(percept_bench_label_rpc PRIVATE
                           PERCEPT_SOURCE_DIR="${PERCEPT_SOURCE_ROOT}")

# amn: learning, labeling, inference scaling and dlib's graph labeling
# trainer as a peer (percept_bench_amn); the amn vs pointwise table as JSON
# (percept_amn_eval, for docs/BENCHMARKS.md).
find_package(LAPACK REQUIRED)
add_executable(percept_bench_amn amn_bench.cc)
target_link_libraries(percept_bench_amn PRIVATE percept_core percept_warnings
                      benchmark::benchmark LAPACK::LAPACK)
target_compile_definitions(percept_bench_amn PRIVATE PERCEPT_SOURCE_DIR="${PERCEPT_SOURCE_ROOT}")
add_executable(percept_amn_eval amn_eval.cc)
target_link_libraries(percept_amn_eval PRIVATE percept_core percept_warnings)
target_compile_definitions(percept_amn_eval PRIVATE PERCEPT_SOURCE_DIR="${PERCEPT_SOURCE_ROOT}")

# core/sim: ray casting, the 1 M-ray laser scan, TOF and Kinect frames, scene builds.
add_executable(percept_bench_sim sim_bench.cc)
target_link_libraries(percept_bench_sim PRIVATE percept_core percept_warnings benchmark::benchmark)
