# libFuzzer targets (Clang only): every fuzz_*.cpp is a fuzzer built with ASan + UBSan.
# ctest runs each for SMCMPC_FUZZ_SECONDS on a scratch corpus seeded from corpus/<name>/.
if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "SMCMPC_BUILD_FUZZERS needs Clang (configure with the 'fuzz' preset)")
endif()
set(SMCMPC_FUZZ_SECONDS 30 CACHE STRING "Seconds each fuzzer runs under ctest")

file(GLOB SMCMPC_FUZZ_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/fuzz_*.cpp")
foreach(src IN LISTS SMCMPC_FUZZ_SOURCES)
  get_filename_component(name "${src}" NAME_WE)
  string(REGEX REPLACE "^fuzz_" "" short "${name}")
  add_executable(${name} "${src}")
  target_link_libraries(${name} PRIVATE smcmpc::smcmpc)
  if(TARGET smcmpc::sim)
    target_link_libraries(${name} PRIVATE smcmpc::sim)
  endif()
  target_include_directories(${name} PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}")
  target_compile_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined
                                         -fno-sanitize-recover=undefined -Wall -Wextra)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined)
  set(work "${CMAKE_CURRENT_BINARY_DIR}/corpus-${short}")
  file(MAKE_DIRECTORY "${work}")
  add_test(NAME ${name}.run
           COMMAND ${name} -max_total_time=${SMCMPC_FUZZ_SECONDS} -print_final_stats=1
                   "${work}" "${CMAKE_CURRENT_SOURCE_DIR}/corpus/${short}")
  set_tests_properties(${name}.run PROPERTIES LABELS "fuzz" TIMEOUT 600)
endforeach()
