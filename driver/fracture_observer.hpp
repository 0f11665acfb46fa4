#pragma once
// The fracture analysis of a run (called at its end by the fracture_tracking observer,
// outputs/fracture_tracking.cpp, and mid-run by the Python module): the shared post-processing
// (fracture/) reads the network and the bars' states through the front-end-neutral FractureInput
// and reports crack length and speed, branching, fractured area and fragments.  The crack
// history is rebuilt from the bars' break times (recorded every solver.tracking_interval steps),
// so nothing is analysed inside the time-step loop.
#include <filesystem>
#include <nlohmann/json.hpp>

#include "../solver/simulation.hpp"
#include "model.hpp"

namespace ldem {

// Writes DIR/fracture.csv and the /fracture group of DIR/results.h5 (the writer must be closed),
// and returns the `fracture` object of summary.json.  With an empty DIR nothing is written (the
// Python module's mid-run analysis).
// `state` and `damage` come from either solver (explicit: times in s; quasi-static: pseudo-times
// step/steps).
nlohmann::json observe_fracture(const Model& model, const State& state,
                                const std::vector<double>& damage,
                                const std::filesystem::path& dir);

}  // namespace ldem
