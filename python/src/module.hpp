#pragma once
// The pieces of rowpilot._rowpilot, each binding its own part of the library.

#include <pybind11/pybind11.h>

void bind_plans(pybind11::module_& m);
