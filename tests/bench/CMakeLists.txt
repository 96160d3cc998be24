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
# tabletop (bln paper): one scene end to end, segmentation, training
# (percept_bench_tabletop); Table I / II on simulated views and the mOSD
# figures as JSON (percept_tabletop_eval, for docs/BENCHMARKS.md).
add_executable(percept_bench_tabletop tabletop_bench.cc)
target_link_libraries(percept_bench_tabletop PRIVATE percept_core percept_warnings
                      benchmark::benchmark)
add_executable(percept_tabletop_eval tabletop_eval.cc)
target_link_libraries(percept_tabletop_eval PRIVATE percept_core percept_warnings opencv_ml)
add_executable(percept_amn_eval amn_eval.cc)
target_link_libraries(percept_amn_eval PRIVATE percept_core percept_warnings)
target_compile_definitions(percept_amn_eval PRIVATE PERCEPT_SOURCE_DIR="${PERCEPT_SOURCE_ROOT}")

# core/sim: ray casting, the 1 M-ray laser scan, TOF and Kinect frames, scene builds.
add_executable(percept_bench_sim sim_bench.cc)
target_link_libraries(percept_bench_sim PRIVATE percept_core percept_warnings benchmark::benchmark)
# The amn paper's facade experiment (section 4) on simulated scans: labeling
# and occlusion completion against ground truth (for docs/BENCHMARKS.md).
add_executable(percept_completion_eval completion_eval.cc)
target_link_libraries(percept_completion_eval PRIVATE percept_core percept_warnings)
target_compile_definitions(percept_completion_eval PRIVATE PERCEPT_SOURCE_DIR="${PERCEPT_SOURCE_ROOT}")

# A large cloud (default 10 M points) uploaded to a perceptd process and
# labeled by upload_id; prints the server's peak resident memory.
add_executable(percept_large_cloud large_cloud_bench.cc ../integration/process.cc)
target_link_libraries(percept_large_cloud PRIVATE percept_server_test_util percept_rpc
                      percept_warnings)

# Load: 16 clients label for a bounded time against a perceptd process;
# zero errors and flat resident memory required (latency only reported).
add_executable(percept_load load_bench.cc ../integration/process.cc)
target_link_libraries(percept_load PRIVATE percept_server_test_util percept_rpc percept_warnings)
add_test(NAME load_test COMMAND percept_load $<TARGET_FILE:perceptd> --clients 16 --seconds 20)
set_tests_properties(load_test PROPERTIES TIMEOUT 180 RUN_SERIAL TRUE)

# The service section of docs/BENCHMARKS.md: Label in-process vs through
# perceptd for 10 k / 100 k / 1 M points and the loopback transport floor.
add_executable(percept_bench_service label_rpc_bench.cc)
target_link_libraries(percept_bench_service PRIVATE percept_server percept_warnings
                      benchmark::benchmark)
target_compile_definitions(percept_bench_service PRIVATE PERCEPT_BENCH_SERVICE
                           PERCEPT_SOURCE_DIR="${PERCEPT_SOURCE_ROOT}")

# rgbd (rgbd-mrf paper): each stage of the MRF and the geometric baseline on
# one 640 x 480 simulated room frame (percept_bench_rgbd); Table I comes
# from `percept eval rgbd`.
add_executable(percept_bench_rgbd rgbd_bench.cc)
target_link_libraries(percept_bench_rgbd PRIVATE percept_core percept_warnings benchmark::benchmark)
# Pictures of both methods on the real frames of ../shared/data/rgbd and mOSD (docs/images).
add_executable(percept_rgbd_render rgbd_render.cc)
target_link_libraries(percept_rgbd_render PRIVATE percept_core percept_warnings opencv_imgcodecs)
# kitchen (kitchen CRF paper): Table IV, fixtures, hinges, multi-LoD vs
# RANSAC and the whole map's time on simulated kitchens, as JSON
# (percept_kitchen_eval, for docs/BENCHMARKS.md).
add_executable(percept_kitchen_eval kitchen_eval.cc)
target_link_libraries(percept_kitchen_eval PRIVATE percept_core percept_render percept_warnings)
# The cascade paper's Table I, pose errors and match quality on simulated
# laser scans (for docs/benchmarks/localize.sh).
add_executable(percept_localize_eval localize_eval.cc)
target_link_libraries(percept_localize_eval PRIVATE percept_core percept_warnings opencv_objdetect)
# One scan through the whole localizer, Google Benchmark
# (PERCEPT_LOCALIZE_CASCADES=DIR of saved cascades).
add_executable(percept_bench_localize localize_bench.cc)
target_link_libraries(percept_bench_localize PRIVATE percept_core percept_warnings
                      benchmark::benchmark)
# Real data: ICP of 3DTK scan001 onto scan000 from their pose files, with D.
add_executable(percept_localize_real localize_real.cc)
target_link_libraries(percept_localize_real PRIVATE percept_core percept_warnings)
# occlusion completion (amn paper, sections 3-4): label + complete a
# 100 k-point simulated facade, stage times (percept_bench_completion).
add_executable(percept_bench_completion completion_bench.cc)
target_link_libraries(percept_bench_completion PRIVATE percept_core percept_warnings
                      benchmark::benchmark)
target_compile_definitions(percept_bench_completion PRIVATE PERCEPT_SOURCE_DIR="${PERCEPT_SOURCE_ROOT}")
# the real-scan smoke test: one Oakland file completed, a picture
# (percept_completion_oakland; docs/benchmarks/completion.sh).
add_executable(percept_completion_oakland completion_oakland.cc)
target_link_libraries(percept_completion_oakland PRIVATE percept_render percept_core
                      percept_warnings)
target_compile_definitions(percept_completion_oakland PRIVATE PERCEPT_SOURCE_DIR="${PERCEPT_SOURCE_ROOT}")
