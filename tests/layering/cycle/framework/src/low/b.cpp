#include "low/b.hpp"

#include "low/a.hpp"  // b.cpp needs a, a.hpp needs b
