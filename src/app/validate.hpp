// `sedem validate`: the fast physics checks as a table.
#pragma once
#include <ostream>

namespace sedem::app {

// Runs validation::fast_checks, prints name, reference, measured, tolerance, pass; true if all pass.
bool run_validation(int threads, std::ostream& out);

}  // namespace sedem::app
