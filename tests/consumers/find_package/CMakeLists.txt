# Builds against an installed smcmpc: cmake -DCMAKE_PREFIX_PATH=<prefix>.
cmake_minimum_required(VERSION 3.21)
project(smcmpc_consumer_find_package LANGUAGES CXX)
find_package(smcmpc 0.1 REQUIRED)
add_executable(consumer ../consumer.cpp)
target_link_libraries(consumer PRIVATE smcmpc::smcmpc)
