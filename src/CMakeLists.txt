# The compiled simulation harness, smcmpc::sim (SUNDIALS CVODE), arrives with the simulator.
