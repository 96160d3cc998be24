# Generated code of the wire contract: percept_proto (messages, used by core/
# for models and conversions) and percept_grpc (the service, used by server/
# and clients/). Python stubs go to ${CMAKE_BINARY_DIR}/python.
set(PROTO_FILES percept/v1/cloud.proto percept/v1/model.proto percept/v1/perception.proto)
set(GEN_DIR ${CMAKE_CURRENT_BINARY_DIR}/gen)
set(PY_DIR ${CMAKE_BINARY_DIR}/python)
file(MAKE_DIRECTORY ${GEN_DIR} ${PY_DIR})
find_program(GRPC_CPP_PLUGIN grpc_cpp_plugin REQUIRED)
find_program(GRPC_PYTHON_PLUGIN grpc_python_plugin)

set(MSG_SRCS)
set(GRPC_SRCS)
set(ALL_GEN)
foreach(proto ${PROTO_FILES})
  string(REGEX REPLACE "\\.proto$" "" stem ${proto})
  list(APPEND MSG_SRCS ${GEN_DIR}/${stem}.pb.cc)
  list(APPEND ALL_GEN ${GEN_DIR}/${stem}.pb.cc ${GEN_DIR}/${stem}.pb.h)
endforeach()
list(APPEND GRPC_SRCS ${GEN_DIR}/percept/v1/perception.grpc.pb.cc)

set(PROTO_ABS)
foreach(proto ${PROTO_FILES})
  list(APPEND PROTO_ABS ${CMAKE_CURRENT_SOURCE_DIR}/${proto})
endforeach()

add_custom_command(
  OUTPUT ${ALL_GEN} ${GRPC_SRCS} ${GEN_DIR}/percept/v1/perception.grpc.pb.h
  COMMAND protobuf::protoc -I ${CMAKE_CURRENT_SOURCE_DIR} --cpp_out=${GEN_DIR}
          --grpc_out=${GEN_DIR} --plugin=protoc-gen-grpc=${GRPC_CPP_PLUGIN} ${PROTO_FILES}
  WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}
  DEPENDS ${PROTO_ABS}
  COMMENT "Generating C++ from percept/v1 protos")

add_library(percept_proto STATIC ${MSG_SRCS})
target_include_directories(percept_proto SYSTEM PUBLIC ${GEN_DIR})
target_link_libraries(percept_proto PUBLIC protobuf::libprotobuf)

add_library(percept_grpc STATIC ${GRPC_SRCS})
target_link_libraries(percept_grpc PUBLIC percept_proto gRPC::grpc++)

if(GRPC_PYTHON_PLUGIN)
  add_custom_command(
    OUTPUT ${PY_DIR}/percept/v1/perception_pb2_grpc.py
    COMMAND protobuf::protoc -I ${CMAKE_CURRENT_SOURCE_DIR} --python_out=${PY_DIR}
            --grpc_out=${PY_DIR} --plugin=protoc-gen-grpc=${GRPC_PYTHON_PLUGIN} ${PROTO_FILES}
    COMMAND ${CMAKE_COMMAND} -E touch ${PY_DIR}/percept/__init__.py ${PY_DIR}/percept/v1/__init__.py
    WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}
    DEPENDS ${PROTO_ABS}
    COMMENT "Generating Python stubs from percept/v1 protos")
  add_custom_target(percept_python_stubs ALL DEPENDS ${PY_DIR}/percept/v1/perception_pb2_grpc.py)
endif()
