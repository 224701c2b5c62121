#include "spinvar/low/api.hpp"

#include "high/b.hpp"  // the low stage reaching up
