# hil::shm - segments with validated headers, SPSC rings and latest-value channels, liveness.
add_library(hil_shm segment.cpp)
add_library(hil::shm ALIAS hil_shm)
target_link_libraries(hil_shm PUBLIC hil::core Boost::headers Threads::Threads rt)
hil_folder_includes(hil_shm shm)
