// `sedem sweep`: one scenario over the Cartesian product of --set value lists and seeds, each member a child
// `sedem run` in its own directory, J at a time; resumable; aggregated into sweep.csv and ensemble.csv.
#pragma once
#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace sedem::app {

struct SweepOptions {
  std::filesystem::path scenario_file;
  std::vector<std::string> sets;        // "key=v1,v2,..." each; one value is a fixed override
  int seeds = 0;                        // seeds 1..seeds (0: not given)
  std::vector<std::int64_t> seed_list;  // explicit seeds instead of --seeds
  int jobs = 1;                         // members run at once
  int threads_per_job = 0;              // 0: max(1, cores / jobs)
  std::filesystem::path output_dir;     // the sweep directory
  bool force = false;                   // replace a sweep of another definition, or use a non-empty directory
  std::filesystem::path executable;     // the sedem binary the members run (see self_executable)
};

// Runs the sweep. Returns 0 when every member finished, 1 when some failed (the others still ran and are
// aggregated), 3 when stopped by SIGINT/SIGTERM (running members checkpoint; the same command continues).
// Throws InputError for a bad definition, a member's invalid scenario or a refused directory: nothing is written.
int run_sweep(const SweepOptions& options);

// This process's binary: /proc/self/exe, else argv0 made absolute when it names a path.
std::filesystem::path self_executable(const char* argv0);

// The values of a --set list split at the commas outside brackets, braces and quotes, each trimmed:
// "1,2" -> {1, 2}; "[0,7],[1,2]" -> {[0,7], [1,2]}; "\"a,b\",c" -> {"a,b", c}.
std::vector<std::string> split_set_values(std::string_view list);

// Two-sided 95 % quantile of Student's t with `dof` degrees of freedom (Boost.Math); NaN below 1.
double student_t95(int dof);

// Mean, sample standard deviation (n - 1) and 95 % confidence half-width t(n-1) s / sqrt(n) of the values;
// std and ci95 are NaN for one value, everything NaN for none.
struct EnsembleStats {
  double mean, std, ci95;
};
EnsembleStats ensemble_stats(std::span<const double> values);

}  // namespace sedem::app
