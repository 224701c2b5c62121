#pragma once
// JSON output that people read and diff: indented two spaces, containers of scalars kept on
// one line when they fit in 100 columns, doubles in their shortest exact form and always with a
// '.' or an exponent (so that they read back as doubles), NaN and infinity as null.
#include <boost/json.hpp>
#include <string>

namespace spinvar {

// A double as a JSON value: null when it is NaN or infinite (JSON has neither).
boost::json::value json_number(double x);

// Appends `v` to `out`, its nested lines indented by `indent` + 2 spaces (the first line is not
// indented: it continues whatever `out` holds).
void write_json(std::string& out, const boost::json::value& v, int indent = 0);

// The whole document `v` as text, ending in a newline: what a .json file holds.
std::string json_text(const boost::json::value& v);

}  // namespace spinvar
