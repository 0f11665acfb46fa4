#pragma once
// The run loop: steps the simulation to the end time and drives its observers (ledger and
// reaction series, snapshots, checkpoints, progress line, summary, pictures).
#include <filesystem>
#include <string>
#include <vector>

#include "model.hpp"

namespace ldem {

struct RunOptions {
  std::filesystem::path out_dir;
  int threads = 1;        // 0: default_thread_count of the model
  bool restart = false;   // continue from out_dir/checkpoint.h5
  bool progress = true;   // progress line on stderr
  bool plots = true;      // draw pictures at the end (also needs output.plots)
  std::string case_text;  // the case as given, stored as out_dir/case.toml
  std::vector<std::string> overrides;
};

enum class RunStatus { completed, interrupted, blowup };

// Threads when none are asked for: all cores, but at most one per kBarsPerThread bars.  A step of
// a small model is a few OpenMP barriers around little work, so a second thread costs more than
// it brings; measured on 2 cores, idle machine, passive waits (ldem's default): cases/07 (2,233
// bonds) 1.57 s on 1 thread against 3.3 s on 2, validation/impact_breakage/silc.toml (4,851) 1.13
// against 1.36 s, cases/05 (96,321 bars) 1.21 against 1.09 s.  Results do not depend on it.
inline constexpr std::size_t kBarsPerThread = 20000;
int default_thread_count(std::size_t bars);

// Returns the status; throws CaseError / std::runtime_error for setup and I/O failures.
RunStatus run_case(const CaseSpec& spec, const RunOptions& options);

// `ldem info`: counts, mass, time steps, memory, as printable text.
std::string describe_case(const CaseSpec& spec, int threads);

}  // namespace ldem
