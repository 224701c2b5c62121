#pragma once
#include "spinvar/low/api.hpp"
