# Every bench_*.cpp is a program of its own (Google Benchmark). ctest runs each once as a short
# smoke run (label "bench"); real measurements are run by hand, see docs/solvers.md.
find_package(benchmark REQUIRED)

# Extra arguments per program, before the Google Benchmark flags.
set(SMCMPC_BENCH_ARGS_bench_box_qp "${SMCMPC_DATA_DIR}/mpc_qp_2k.bin")

file(GLOB SMCMPC_BENCH_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/bench_*.cpp")
add_custom_target(smcmpc-benchmarks)  # `cmake --build --preset benchmarks`
foreach(src IN LISTS SMCMPC_BENCH_SOURCES)
  get_filename_component(name "${src}" NAME_WE)
  if(name MATCHES "^bench_sim" AND NOT TARGET smcmpc::sim)
    continue()
  endif()
  add_executable(${name} "${src}")
  add_dependencies(smcmpc-benchmarks ${name})
  target_link_libraries(${name} PRIVATE smcmpc::smcmpc smcmpc_instances benchmark::benchmark)
  if(name MATCHES "^bench_sim")
    target_link_libraries(${name} PRIVATE smcmpc::sim)
  endif()
  target_include_directories(${name} PRIVATE "${PROJECT_SOURCE_DIR}/tests")
  smcmpc_internal_target(${name})
  add_test(NAME ${name}.smoke
           COMMAND ${name} ${SMCMPC_BENCH_ARGS_${name}} --benchmark_min_time=0.01)
  set_tests_properties(${name}.smoke PROPERTIES LABELS "bench")
endforeach()
