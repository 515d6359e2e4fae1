#pragma once
// The console's relay from the page to the rig's processes (rig/console.hpp). A change is all
// or nothing: every running process checks it first (one that rejects it rejects it for both);
// then each sets it in turn, and if one refuses its set (or does not answer) after another has
// applied it, the relay undoes it there, so that the two never disagree. One change at a time.
#include <string>
#include <utility>

#include "scope/scope_options.hpp"

namespace hil::scope {

/// An HTTP status and its JSON body.
struct RelayAnswer {
  int status = 200;
  std::string body;
};

/// @nonrt Relays `set` (key=value) to the rig of o.instance.
RelayAnswer relay_change(const Options& o, const std::string& set);

/// @nonrt {token_required, plant: its `get` answer or null, controller: ...}
std::string live_settings_json(const Options& o);

}  // namespace hil::scope
