#pragma once
// The run loop of the quasi-static route (solver.method = "quasi_static"): the control steps of
// solver/quasi_static.hpp driving the same observers as an explicit run (ledger, reactions,
// snapshots, fracture post-processing, summary, pictures).
#include "run.hpp"

namespace ldem {

RunStatus run_quasi_static(const CaseSpec& spec, const RunOptions& options);
std::string describe_quasi_static_case(const CaseSpec& spec);

}  // namespace ldem
