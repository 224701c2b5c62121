#pragma once
// Numbers as text for the output files (CSV, JSON, gnuplot data).
#include <string>

namespace spinvar {

// The shortest text that reads back to the same double (exact round trip, unlike %.15g, and
// shorter than %.17g for values such as 0.1): "0.1", "1e+300", "-0"; "nan", "inf", "-inf".
std::string number_text(double x);

}  // namespace spinvar
