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
  # In the -O0 test tree the smoke runs (bench_box_qp checks the 2000-problem data file first)
  # get the same optimisation as the hot libraries.
  target_compile_options(${name} PRIVATE ${SMCMPC_LIB_OPT_FLAGS})
  add_test(NAME ${name}.smoke
           COMMAND ${name} ${SMCMPC_BENCH_ARGS_${name}} --benchmark_min_time=0.01)
  set_tests_properties(${name}.smoke PROPERTIES LABELS "bench")
endforeach()
