#pragma once
// A stepper advances one solver by one step (explicit dynamics) or one control increment
// (quasi-static loading) and shows what the observers read: the step count and time, the energy
// ledger and the reading (reactions, displacements) of the last record, the state and the bars'
// damage (snapshots, fracture input).  It also decides its own schedule (which steps are recorded
// and snapshotted) and what it adds to summary.json.  The run loop (run_loop.hpp) drives either
// stepper and the observers (observer.hpp) the same way.
#include <cstdint>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "../io/checkpoint.hpp"
#include "../io/results_writer.hpp"
#include "../solver/energy_ledger.hpp"
#include "../solver/simulation.hpp"
#include "../solver/state.hpp"
#include "fracture_observer.hpp"
#include "run.hpp"

namespace ldem {

class Stepper {
 public:
  virtual ~Stepper() = default;

  // One step or increment.  `recorded`: a ledger and a reading are to be recorded after it;
  // `blowup`: the state is no longer finite (the message says where), nothing is recorded.
  struct Advance {
    bool recorded = false;
    std::optional<std::string> blowup;
  };
  virtual Advance advance() = 0;
  // After a recorded step: a runaway the ledger shows (the energy balance off by far more than
  // the scheme's error allows), as a blow-up message.
  [[nodiscard]] virtual std::optional<std::string> runaway() const { return std::nullopt; }

  [[nodiscard]] virtual std::int64_t step() const = 0;      // steps or increments done
  [[nodiscard]] virtual std::int64_t end_step() const = 0;  // steps or increments asked for
  [[nodiscard]] double time() const { return state().time; }
  [[nodiscard]] virtual const State& state() const = 0;
  [[nodiscard]] virtual std::vector<double> bar_damage() const = 0;
  [[nodiscard]] virtual std::size_t broken_bar_count() const = 0;
  [[nodiscard]] virtual std::size_t crushed_bar_count() const = 0;
  // What the fracture analysis reads of the current state (fracture_observer.hpp).
  [[nodiscard]] virtual FractureInputData fracture_input() const = 0;
  // The ledger and the reading of the last record (the reading with the columns of metadata()).
  [[nodiscard]] virtual const EnergyLedger& ledger() const = 0;
  [[nodiscard]] virtual const Reading& reading() const = 0;
  // Names of the reading's motions and probes, the time step, for results.h5 and the CSV files.
  [[nodiscard]] virtual const RunMetadata& metadata() const = 0;
  // Particle runs record the particle terms of the ledger too (energy_columns).
  [[nodiscard]] virtual bool particle_ledger() const { return false; }
  // The leading columns of reactions.csv and their values at the last record (explicit: the
  // time; quasi-static: the increment's control record); the reading's columns follow.
  [[nodiscard]] virtual std::vector<std::string> control_columns() const = 0;
  [[nodiscard]] virtual std::vector<double> control_values() const = 0;
  // The particles' virial stress for a snapshot (empty for the lattice).
  [[nodiscard]] virtual std::vector<double> snapshot_stress() { return {}; }

  // The schedule: a record of the state as it is before the first step (quasi-static: step 0),
  // and whether the state at step n is owed a snapshot during the loop.
  [[nodiscard]] virtual bool record_at_start() const { return false; }
  [[nodiscard]] virtual bool snapshot_owed(std::int64_t n) const = 0;
  // The run ends with `status`; returns true if a last record and snapshot are owed (the
  // explicit run measures its final ledger).
  virtual bool finish(RunStatus status) = 0;

  // The largest |balance error| / max external work of the run so far.
  [[nodiscard]] virtual double max_relative_balance_error() const = 0;
  // A completed run whose ledger did not close within `threshold`: why (exit code 5).
  [[nodiscard]] virtual std::optional<std::string> balance_failure(double threshold) const {
    (void)threshold;
    return std::nullopt;
  }

  // Checkpoints: whether this stepper keeps them, its part of one, and a restart from one.
  [[nodiscard]] virtual bool checkpoints() const { return false; }
  virtual void save(Checkpoint& cp) const { (void)cp; }
  virtual void load(Checkpoint& cp) { (void)cp; }

  // Its part of summary.json (solver name, time step, solver statistics) for `status` (the
  // text of summary.json: "running", "completed", ..., "output_error", "internal_error").
  virtual void summarise(nlohmann::json& summary, const std::string& status) const = 0;
  // What summary.json says in "restart" when the run ends with `status` (null: nothing).
  [[nodiscard]] virtual nlohmann::json restart_advice(const std::string& status,
                                                      const std::filesystem::path& dir) const = 0;
  // The progress line (without its end), the closing line on stdout, and the note on stderr
  // for an interrupted run (empty: none).
  [[nodiscard]] virtual std::string progress_text(double steps_per_second) const = 0;
  [[nodiscard]] virtual std::vector<std::string> closing_lines(const std::string& case_name,
                                                               const std::string& status,
                                                               double wall) const = 0;
  [[nodiscard]] virtual std::string interrupted_note(const std::filesystem::path& dir) const {
    (void)dir;
    return {};
  }
};

// The rows a record appends to energy.csv and reactions.csv, and their columns.
std::vector<std::string> energy_series_columns(const Stepper& s);
std::vector<double> energy_series_row(const Stepper& s);
std::vector<std::string> reaction_series_columns(const Stepper& s);
std::vector<double> reaction_series_row(const Stepper& s);

const char* status_name(RunStatus s);

}  // namespace ldem
