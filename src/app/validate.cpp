// Table printer for `sedem validate`.
#include "app/validate.hpp"


#include <fmt/format.h>
#include <fmt/ostream.h>

#include "validation/checks.hpp"
#include "parallel/team.hpp"

namespace sedem::app {

bool run_validation(int threads, std::ostream& out) {
  if (threads > 0) parallel::set_threads(threads);
  const auto results = validation::fast_checks();
  fmt::print(out, "{:<44} {:<28} {:>13} {:>13} {:>10} {:>10}  {}\n", "check", "quantity", "reference", "measured",
             "error", "tolerance", "pass");
  int failed = 0;
  for (const auto& r : results) {
    fmt::print(out, "{:<44} {:<28} {:>13.6g} {:>13.6g} {:>10.2e} {:>10.1e}  {}\n", r.name, r.quantity, r.reference,
               r.measured, r.error(), r.tolerance, r.pass() ? "yes" : "NO");
    failed += r.pass() ? 0 : 1;
  }
  fmt::print(out, "{} passed, {} failed\n", results.size() - static_cast<std::size_t>(failed), failed);
  return failed == 0;
}

}  // namespace sedem::app
