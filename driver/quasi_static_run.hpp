#pragma once
// The quasi-static route (solver.method = "quasi_static"): the control increments of
// quasi_static_stepper.hpp through the same run loop and observers as an explicit run.
#include "run.hpp"

namespace ldem {

RunStatus run_quasi_static(const CaseSpec& spec, const RunOptions& options);
std::string describe_quasi_static_case(const CaseSpec& spec);

}  // namespace ldem
