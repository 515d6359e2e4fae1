# hil::dds - the wire over the network on Eclipse Cyclone DDS (Debian cyclonedds-dev; types in
# IDL compiled by its idlc at build time): a bridge that plays the far side of a process's
# private virtual wire; the one part that needs the DDS engine: without cyclonedds-dev,
# wire.kind = "dds" is refused with a message naming it.
if(CycloneDDS_FOUND)
  add_library(hil_dds dds_settings.cpp dds_bridge.cpp dds_table.cpp)
else()
  add_library(hil_dds dds_settings.cpp dds_bridge_absent.cpp)
endif()
add_library(hil::dds ALIAS hil_dds)
target_link_libraries(hil_dds PUBLIC hil::daq Threads::Threads)
hil_folder_includes(hil_dds daq/dds)
if(CycloneDDS_FOUND)
  idlc_generate(TARGET hil_wire_idl FILES wire_sample.idl)
  target_link_libraries(hil_dds PRIVATE hil_wire_idl CycloneDDS::ddsc)
  target_compile_definitions(hil_dds PUBLIC HIL_HAVE_DDS=1)
else()
  message(WARNING "Cyclone DDS not found (Debian cyclonedds-dev): building without wire.kind = \"dds\"")
  target_compile_definitions(hil_dds PUBLIC HIL_HAVE_DDS=0)
endif()
if(CycloneDDS_FOUND)
  # A third participant for the tests: counts the rig's samples, or injects malformed ones.
  add_executable(dds_probe dds_probe.cpp)
  target_link_libraries(dds_probe PRIVATE hil::dds hil_wire_idl CycloneDDS::ddsc CLI11::CLI11)
endif()
