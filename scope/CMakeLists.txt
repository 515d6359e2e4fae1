# scope_server - the live scope: reads the rig's telemetry taps (rig/scope_tap.hpp) and serves
# the page in scope/www over HTTP and a WebSocket (Boost.Beast, header-only in libboost-dev).
# Its parts: the tap hub, the HTTP routes, the change relay, the connections and their limits.
add_executable(scope_server scope_server.cpp scope_hub.cpp routes.cpp change_relay.cpp
                            connections.cpp foxglove_session.cpp json_value.cpp)
target_link_libraries(scope_server PRIVATE hil::rig Boost::boost CLI11::CLI11 Threads::Threads)
hil_folder_includes(scope_server scope)
