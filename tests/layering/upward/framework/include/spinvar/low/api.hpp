#pragma once
// A kit header that reaches outside the kit and into an internal header.
#include "low/detail.hpp"
#include "spinvar/high/top.hpp"
