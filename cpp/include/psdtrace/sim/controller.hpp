#pragma once
//! Deprecated (kept for one release): the Controller left `sim/` for the `control` area.
//! Include "psdtrace/control.hpp"; the nominal controller of a simulated plant is
//! nominal_controller_options() in "psdtrace/sim/plant.hpp".
#include "psdtrace/control.hpp"
#include "psdtrace/sim/plant.hpp"
