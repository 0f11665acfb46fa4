#include "stepper.hpp"

#include "../io/csv_writer.hpp"

namespace ldem {

std::vector<std::string> energy_series_columns(const Stepper& s) {
  return energy_columns(s.particle_ledger());
}

std::vector<double> energy_series_row(const Stepper& s) {
  return energy_row(s.ledger(), s.particle_ledger());
}

std::vector<std::string> reaction_series_columns(const Stepper& s) {
  const RunMetadata& m = s.metadata();
  std::vector<std::string> cols = s.control_columns();
  const auto rc = reaction_columns(m.motion_names, m.probe_names);
  cols.insert(cols.end(), rc.begin() + 1, rc.end());  // the reading's own time column replaced
  return cols;
}

std::vector<double> reaction_series_row(const Stepper& s) {
  const RunMetadata& m = s.metadata();
  std::vector<double> row = s.control_values();
  const auto rr = reaction_row(s.reading(), m.motion_names.size(), m.probe_names.size());
  row.insert(row.end(), rr.begin() + 1, rr.end());
  return row;
}

const char* status_name(RunStatus s) {
  switch (s) {
    case RunStatus::completed:
      return "completed";
    case RunStatus::interrupted:
      return "interrupted";
    case RunStatus::blowup:
      return "blowup";
    case RunStatus::balance_error_exceeded:
      return "balance_error_exceeded";
    case RunStatus::output_error:
      return "output_error";
  }
  return "unknown";
}

}  // namespace ldem
