#pragma once
// Pieces both run loops share (run.cpp: explicit dynamics, quasi_static_run.cpp: quasi-static
// loading): the model's part of summary.json, atomic JSON writes, the pictures.
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "../solver/energy_ledger.hpp"
#include "model.hpp"

namespace ldem::detail {

// Case, counts and mass of the model (the fields every summary.json starts with).
nlohmann::json model_summary(const Model& model);
nlohmann::json grain_summary(const Model& model, const State& st);
// The ledger as the summary's "energy" object.
nlohmann::json energy_summary(const EnergyLedger& e, double max_relative_balance_error);
// DIR/summary.json via a temporary file and rename.
void write_json_atomically(const std::filesystem::path& file, const nlohmann::json& j);
// DIR/case.toml, the case as run: without overrides the file as given (its comments kept); with
// overrides the resolved case (CaseSpec::resolved_toml, which parses to the case that ran) headed
// by the source and the overrides, so that `ldem run DIR/case.toml` repeats the run.
void write_case_as_run(const std::filesystem::path& dir, const std::string& case_text,
                       const std::vector<std::string>& overrides, const std::string& source,
                       const std::string& resolved_toml);
// post/plot_run.py on DIR; a failure is a warning, the results stand.
void draw_pictures(const std::filesystem::path& dir);

}  // namespace ldem::detail
