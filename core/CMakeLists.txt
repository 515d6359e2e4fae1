# Header-only vocabulary shared by every library: Expected/Error and the monotonic clock.
add_library(hil_core INTERFACE)
add_library(hil::core ALIAS hil_core)
hil_folder_includes(hil_core core)
add_library(ehs_hil::core ALIAS hil_core)
