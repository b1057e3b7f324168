#pragma once
// The pieces of rowpilot._rowpilot, each binding its own part of the library.

#include <pybind11/pybind11.h>

void bind_plans(pybind11::module_& m);     // plan.cpp: Field, Trajectory, plan, smooth
void bind_tracking(pybind11::module_& m);  // track.cpp: track, bench
void bind_link(pybind11::module_& m);      // link.cpp: protocol, Emulator, emulate
