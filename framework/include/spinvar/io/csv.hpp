#pragma once
// CSV as RFC 4180 says (LF line ends): fields with a comma, a quote or a line break are quoted,
// quotes doubled. Numbers go through number_text (number_text.hpp) for an exact round trip.
#include <string>
#include <string_view>
#include <vector>

namespace spinvar {

// One field, quoted only when it must be.
std::string csv_field(std::string_view s);

// One record: the fields through csv_field, separated by commas, ending in '\n'.
std::string csv_row(const std::vector<std::string>& fields);

}  // namespace spinvar
