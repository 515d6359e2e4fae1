# scope_server - the live scope: reads the rig's telemetry taps (rig/scope_tap.hpp) and serves
# the page in scope/www over HTTP and a WebSocket (Boost.Beast, header-only in libboost-dev).
add_executable(scope_server scope_server.cpp)
target_link_libraries(scope_server PRIVATE hil::rig Boost::boost CLI11::CLI11 Threads::Threads)
