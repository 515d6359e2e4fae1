# hil::daq - one analog I/O interface; the virtual wire over hil::shm and comedi cards.
add_library(hil_daq analog_channel.cpp adc_model.cpp virtual_wire.cpp comedi_io.cpp)
add_library(hil::daq ALIAS hil_daq)
target_link_libraries(hil_daq PUBLIC hil::shm ${COMEDI_LIBRARY})
target_include_directories(hil_daq PUBLIC ${COMEDI_INCLUDE_DIR})
