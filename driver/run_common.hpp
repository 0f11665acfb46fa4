#pragma once
// What the run loop (run_loop.hpp), its fronts (run.cpp, quasi_static_run.cpp) and the
// observers (outputs/) share: the model's part of summary.json, atomic JSON writes, the case as
// run, the pictures, stop signals, the output folder's checks and lock (run_common.cpp).
#include <cstdint>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "../solver/energy_ledger.hpp"
#include "model.hpp"

namespace ldem::detail {

// A run is identified by its case text and overrides (FNV-1a 64); a restart must use the same, or
// DIR/case.toml, the case as run (the fingerprint of that text without overrides).
std::uint64_t run_fingerprint(const std::string& text, const std::vector<std::string>& overrides);

// Case, counts and mass of the model (the fields every summary.json starts with).
nlohmann::json model_summary(const Model& model);
nlohmann::json grain_summary(const Model& model, const State& st);
// The ledger as the summary's "energy" object.
nlohmann::json energy_summary(const EnergyLedger& e, double max_relative_balance_error);
// DIR/summary.json via a temporary file and rename (OutputError if it cannot be written).
void write_json_atomically(const std::filesystem::path& file, const nlohmann::json& j);
// DIR/case.toml, the case as run: without overrides the file as given (its comments kept); with
// overrides the resolved case (CaseSpec::resolved_toml, which parses to the case that ran) headed
// by the source and the overrides, so that `ldem run DIR/case.toml` repeats the run.  Returns
// the text written; OutputError if it cannot be written.
std::string write_case_as_run(const std::filesystem::path& dir, const std::string& case_text,
                              const std::vector<std::string>& overrides, const std::string& source,
                              const std::string& resolved_toml);

// SIGINT and SIGTERM set a flag the run loops poll (stop_signal(): 0 or the signal); a second
// one of the same kind stops the process at once.
void install_stop_handlers();
int stop_signal();

// Checks --out DIR and creates it: a dangling symbolic link or a file in the way is a bad input
// (CaseError); a folder that cannot be created is an OutputError.
void prepare_output_dir(const std::filesystem::path& dir);

// DIR/.ldem.lock, flock'ed for the run's lifetime and holding its PID: a second run into DIR is
// refused (CaseError naming the holder's PID).  The kernel drops the lock when its holder dies,
// so the file left by a killed run does not block the next one.
class OutputLock {
 public:
  explicit OutputLock(const std::filesystem::path& dir);
  ~OutputLock();
  OutputLock(const OutputLock&) = delete;
  OutputLock& operator=(const OutputLock&) = delete;

 private:
  std::filesystem::path path_;
  int fd_ = -1;
};

// DIR/case.toml (the case as run) is the case file SOURCE itself, and --set overrides would
// replace it by the resolved case: a bad input (CaseError).  Without overrides it is rewritten
// with its own text.
void check_case_file_kept(const std::filesystem::path& dir, const std::string& source,
                          const std::vector<std::string>& overrides);

// Pictures, fracture.csv and temporary files a previous run left in DIR (a run writes them at
// its end, so they would be taken for this run's).
void remove_files_of_an_earlier_run(const std::filesystem::path& dir);

// post/plot_run.py on DIR in a child process; a SIGINT/SIGTERM while it draws is seen.  A
// failure is a warning, the results stand.  draw_pictures: with the system's python3.
enum class Pictures { drawn, failed, interrupted };
Pictures draw_pictures_in_child(const std::filesystem::path& dir, const std::string& python);
Pictures draw_pictures(const std::filesystem::path& dir);

// The run's output could not be written (OutputError `what`): summary.json says so
// ("status": "output_error", "error": what), by an atomic replacement if there is room, else
// in place with only those two fields; if even that fails, stderr says so.
void write_summary_after_output_error(const std::filesystem::path& dir, nlohmann::json summary,
                                      const std::string& what);

}  // namespace ldem::detail
