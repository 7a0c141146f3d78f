// What the sweep's files share (sweep.cpp runs the steps, sweep_definition.cpp, sweep_process.cpp and
// sweep_aggregate.cpp hold them): the parameters and members of a sweep and the functions across those files.
#pragma once
#include <sys/types.h>

#include <csignal>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <map>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "app/sweep.hpp"

namespace sedem::app::sweep_detail {
namespace fs = std::filesystem;
using Json = nlohmann::ordered_json;

constexpr const char* kDefinitionFile = "sweep.json";

// One swept key and its values (a single value is a fixed override).
struct Parameter {
  std::string key;
  std::vector<std::string> values;
};

// One member: a parameter point (one value per swept key) and a seed.
struct Member {
  std::size_t point = 0;
  std::int64_t seed = 0;
  std::vector<std::string> values;  // per parameter, in --set order
  fs::path dir;                     // relative to the sweep directory
  std::string label;                // "key=value, ..., seed S" for messages
};

// sweep_definition.cpp: the definition, the members and the sweep directory.

// The whole file as text (empty when it cannot be read).
std::string read_text(const fs::path& path);
// "key=v1,v2" strings of --set into parameters; InputError listing every malformed one.
std::vector<Parameter> parse_parameters(const std::vector<std::string>& sets);
// The seeds of --seeds N or --seed-list; InputError for both, neither, a negative or a repeated seed.
std::vector<std::int64_t> sweep_seeds(const SweepOptions& o);
// Every member, point by point (the first --set key varies slowest), seeds within a point, with its directory.
std::vector<Member> enumerate_members(const std::vector<Parameter>& params, const std::vector<std::int64_t>& seeds);
// The --set list of a member's `sedem run`: one key=value per parameter, then run.seed.
std::vector<std::string> member_sets(const std::vector<Parameter>& params, const Member& m);
// Loads every member's scenario and places each point's particles once; InputError listing the problems.
void validate_members(const fs::path& file, const std::vector<Parameter>& params, const std::vector<Member>& members);
// The definition recorded in sweep.json: scenario path and text, parameters, seeds.
Json make_definition(const fs::path& scenario, const std::string& text, const std::vector<Parameter>& params,
                     const std::vector<std::int64_t>& seeds);

struct DirPlan {
  bool resume = false;      // DIR holds this very sweep
  bool remove_old = false;  // DIR holds another sweep and --force replaces it
};

// Whether DIR starts, resumes or replaces a sweep; InputError when it is refused.
DirPlan check_sweep_dir(const fs::path& dir, const Json& definition, bool force);

// sweep_process.cpp: the members as child processes.

// The signal (SIGINT, SIGTERM or SIGHUP) received while StopSignals is in force; 0 when none.
extern volatile std::sig_atomic_t g_sweep_signal;

// SIGINT/SIGTERM/SIGHUP set a flag while the members run (the sweep stops starting members and passes the signal on to
// the running ones, which checkpoint); the previous handlers come back at the end.
class StopSignals {
 public:
  StopSignals();
  ~StopSignals();
  StopSignals(const StopSignals&) = delete;
  StopSignals& operator=(const StopSignals&) = delete;

 private:
  struct sigaction old_int_ {
  }, old_term_{}, old_hup_{};
};

// Starts `exe args...` with stdout and stderr appended to `log`, to get SIGTERM should this process die; returns
// the pid. Throws RuntimeError when the process cannot be created or the program cannot be started.
pid_t spawn(const fs::path& exe, const std::vector<std::string>& args, const fs::path& log);
// A child's wait status in words: "exit status 2 (bad input ...)", "killed by signal 9 (Killed)".
std::string describe_status(int wstatus);
// The last lines of a member's log, indented, for a failure report.
std::string log_tail(const fs::path& log, std::size_t lines);

// sweep_aggregate.cpp: sweep.csv and ensemble.csv.

// The numbers that sweep.csv takes from a member's summary.json, in order.
std::vector<std::pair<std::string, double>> summary_numbers(const Json& summary);
// Writes sweep.csv (one row per finished member) and ensemble.csv (one row per point).
void write_aggregates(const fs::path& dir, const std::vector<Parameter>& params, const std::vector<Member>& members,
                      const std::map<std::size_t, std::vector<std::pair<std::string, double>>>& finished,
                      std::size_t point_count);

}  // namespace sedem::app::sweep_detail
