# single_rod_cylinder.fmu, into build/fmus (README.md here).
ehs_hil_add_fmu(single_rod_cylinder SOURCES single_rod_cylinder.cpp)
