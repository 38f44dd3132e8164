// Photovoltaic array for scenario S3 (DESIGN.md §7): the single-diode model of a datasheet
// module, modules in series and strings in parallel. Parameters and their source: docs/simulator.md.
// The array (PvArray) is declared in scenario.hpp, public because a Scenario holds one; here the
// module it is built from.
#pragma once

#include "boostdesign/scenario.hpp"

namespace boostdesign {

// Kyocera KC200GT (datasheet at STC) with the single-diode fit of Villalva, Gazoli & Filho,
// "Comprehensive approach to modeling and simulation of photovoltaic arrays", IEEE Trans.
// Power Electronics 24(5), 2009, Table I/II.
PvModuleParams kyocera_kc200gt();

}  // namespace boostdesign
