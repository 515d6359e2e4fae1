# scope_server - the live scope: reads the rig's telemetry taps (rig/scope_tap.hpp) and serves
# the page in scope/www over HTTP and a WebSocket (Boost.Beast, header-only in libboost-dev).
# Its parts: the tap hub, the HTTP routes, the change relay, the connections and their limits.
# The streams to clients (the tap hub, the Foxglove protocol's sessions and the JSON they send),
# a library of their own for their unit tests.
add_library(hil_scope_stream STATIC scope_hub.cpp foxglove_session.cpp json_value.cpp)
target_link_libraries(hil_scope_stream PUBLIC hil::rig Threads::Threads)
hil_folder_includes(hil_scope_stream scope)
add_executable(scope_server scope_server.cpp routes.cpp change_relay.cpp connections.cpp)
target_link_libraries(scope_server PRIVATE hil_scope_stream Boost::boost CLI11::CLI11)
hil_folder_includes(scope_server scope)
