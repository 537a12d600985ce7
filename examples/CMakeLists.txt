# Example programs. `run-paper-cases` is the target behind `cmake --workflow --preset paper`.
add_executable(smcmpc-params 01_params.cpp)
target_link_libraries(smcmpc-params PRIVATE smcmpc::smcmpc)
smcmpc_internal_target(smcmpc-params)

add_custom_target(run-paper-cases
  COMMAND smcmpc-params
  USES_TERMINAL
  COMMENT "Paper configuration (the flights arrive with the simulator)")
