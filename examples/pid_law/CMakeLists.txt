ehs_hil_add_fmu(pid_law SOURCES pid_law.cpp)
