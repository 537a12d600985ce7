# Builds against an installed smcmpc with its harness: cmake -DCMAKE_PREFIX_PATH=<prefix>.
cmake_minimum_required(VERSION 3.21)
project(smcmpc_consumer_sim LANGUAGES CXX)
find_package(smcmpc 0.1 REQUIRED COMPONENTS sim)
add_executable(sim_consumer sim_consumer.cpp)
target_link_libraries(sim_consumer PRIVATE smcmpc::sim)
