# server tests: base utilities and status mapping, the model store, training
# jobs, and the whole service in-process over gRPC on 127.0.0.1:0.
add_library(percept_server_test_util STATIC test_util.cc)
target_link_libraries(percept_server_test_util PUBLIC percept_server GTest::gtest
                      PRIVATE percept_warnings)

percept_add_test(server_base_test base_test.cc LIBS percept_server_test_util)
percept_add_test(server_model_store_test model_store_test.cc LIBS percept_server_test_util)
percept_add_test(server_rgbd_kind_test rgbd_kind_test.cc LIBS percept_server_test_util)
percept_add_test(server_jobs_test job_manager_test.cc training_test.cc
                 LIBS percept_server_test_util)
percept_add_test(server_bln_kind_test bln_kind_test.cc LIBS percept_server_test_util)
percept_add_test(server_grpc_test grpc_test.cc LIBS percept_server_test_util)
percept_add_test(server_upload_test upload_test.cc LIBS percept_server_test_util percept_rpc)
percept_add_test(server_metrics_test metrics_test.cc
                 LIBS percept_server_test_util percept_rpc PkgConfig::HTTPLIB)
percept_add_test(server_cancel_test cancel_test.cc
                 LIBS percept_server_test_util percept_rpc PkgConfig::HTTPLIB)
percept_add_test(server_security_test security_test.cc LIBS percept_server_test_util percept_rpc)
percept_add_test(server_shared_store_test shared_store_test.cc
                 LIBS percept_server_test_util percept_rpc nlohmann_json::nlohmann_json)
percept_add_test(server_faults_test faults_test.cc LIBS percept_server_test_util percept_rpc)
percept_add_test(server_kitchen_kind_test kitchen_kind_test.cc LIBS percept_server_test_util)
percept_add_test(server_cascade_kind_test cascade_kind_test.cc LIBS percept_server_test_util)
