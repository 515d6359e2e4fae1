#pragma once
// The scope server's HTTP routes: the page and its charting library, the status, the live
// settings and the change relay, and the run browser (finished run folders' CSV files).
#include <boost/beast/http.hpp>

#include "scope/scope_hub.hpp"
#include "scope/scope_options.hpp"

namespace hil::scope {

using Request = boost::beast::http::request<boost::beast::http::string_body>;
using Response = boost::beast::http::response<boost::beast::http::string_body>;

/// @nonrt The answer to one request (GET, or POST /api/change).
Response route(const Request& req, const Options& o, Hub& hub);

/// A short answer of the given status, for requests refused before routing.
Response plain_answer(boost::beast::http::status st, unsigned version, const std::string& text);

}  // namespace hil::scope
