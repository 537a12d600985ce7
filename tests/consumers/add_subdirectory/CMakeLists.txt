# Builds smcmpc as a subproject: cmake -DSMCMPC_SOURCE_DIR=<checkout>.
cmake_minimum_required(VERSION 3.21)
project(smcmpc_consumer_add_subdirectory LANGUAGES CXX)
add_subdirectory("${SMCMPC_SOURCE_DIR}" smcmpc)
# A parent project gets the library and nothing else.
foreach(t test_params smcmpc-params smcmpc-fly smcmpc_sim)
  if(TARGET ${t})
    message(FATAL_ERROR "add_subdirectory(smcmpc) leaked the target ${t} into the parent")
  endif()
endforeach()
add_executable(consumer ../consumer.cpp)
target_link_libraries(consumer PRIVATE smcmpc::smcmpc)
