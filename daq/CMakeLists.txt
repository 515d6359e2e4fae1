# hil::daq - one analog I/O interface; the virtual wire over hil::shm and, when comedilib is
# found (Debian libcomedi-dev), comedi cards. Without it, wire.kind = "comedi" is refused with a
# message naming the package.
add_library(hil_daq analog_channel.cpp adc_model.cpp virtual_wire.cpp reattaching_wire.cpp
                    comedi_backend.cpp)
add_library(hil::daq ALIAS hil_daq)
target_link_libraries(hil_daq PUBLIC hil::shm)
hil_folder_includes(hil_daq daq)
if(COMEDI_LIBRARY AND COMEDI_INCLUDE_DIR)
  target_sources(hil_daq PRIVATE comedi_io.cpp)
  target_link_libraries(hil_daq PUBLIC ${COMEDI_LIBRARY})
  target_include_directories(hil_daq PUBLIC ${COMEDI_INCLUDE_DIR})
  target_compile_definitions(hil_daq PUBLIC HIL_HAVE_COMEDI=1)
else()
  message(WARNING "comedilib not found (Debian libcomedi-dev): building without DAQ card support")
  target_compile_definitions(hil_daq PUBLIC HIL_HAVE_COMEDI=0)
endif()
