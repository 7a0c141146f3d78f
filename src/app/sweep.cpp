// The sweep: the definition (--set lists x seeds) and the in-process validation of every member, the sweep
// directory (fresh, resumed or refused), a pool of child `sedem run` / `sedem resume` processes, and the
// aggregation of the members' summary.json into sweep.csv and ensemble.csv.
#include "app/sweep.hpp"

#include <fcntl.h>
#include <omp.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstring>
#include <deque>
#include <fstream>
#include <limits>
#include <map>
#include <optional>
#include <set>
#include <sstream>
#include <thread>

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <nlohmann/json.hpp>

#include "app/runner.hpp"
#include "core/error.hpp"
#include "io/atomic_file.hpp"
#include "io/csv.hpp"
#include "scenario/insertion.hpp"
#include "scenario/loader.hpp"

extern char** environ;

namespace sedem::app {
namespace fs = std::filesystem;
using Json = nlohmann::ordered_json;

namespace {

constexpr const char* kDefinitionFile = "sweep.json";
constexpr std::size_t kMaxNameLength = 200;  // of a point directory; file systems allow 255 bytes
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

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

std::string trim(std::string_view s) {
  const auto first = s.find_first_not_of(" \t");
  if (first == std::string_view::npos) return {};
  return std::string(s.substr(first, s.find_last_not_of(" \t") - first + 1));
}

std::string read_text(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::string plural(std::size_t n, std::string_view word) {
  return fmt::format("{} {}{}", n, word, n == 1 ? "" : "s");
}

// "key=v1,v2" strings of --set into parameters; InputError listing every malformed one.
std::vector<Parameter> parse_parameters(const std::vector<std::string>& sets) {
  std::vector<Parameter> params;
  std::vector<std::string> errors;
  for (const auto& text : sets) {
    const std::size_t eq = text.find('=');
    if (eq == std::string::npos || trim(text.substr(0, eq)).empty()) {
      errors.push_back(fmt::format("--set {}: expected key=value1,value2,... (e.g. material.adhesion=0,100)", text));
      continue;
    }
    Parameter p{trim(text.substr(0, eq)), split_set_values(text.substr(eq + 1))};
    if (p.key == "run.seed") {
      errors.push_back(
          fmt::format("--set {}: the seed is swept by --seeds N or --seed-list a,b,c, not by --set", text));
      continue;
    }
    if (std::any_of(params.begin(), params.end(), [&](const Parameter& q) { return q.key == p.key; })) {
      errors.push_back(fmt::format("--set {}: key {} is already swept by an earlier --set: expected each key once",
                                   text, p.key));
      continue;
    }
    bool is_ok = true;
    std::set<std::string> seen;
    for (const auto& v : p.values) {
      if (v.empty()) {
        errors.push_back(fmt::format("--set {}: the list has an empty value: expected key=value1,value2,... with no "
                                     "empty entries",
                                     text));
        is_ok = false;
        break;
      }
      if (!seen.insert(v).second) {
        errors.push_back(fmt::format("--set {}: value {} appears twice: expected distinct values", text, v));
        is_ok = false;
        break;
      }
    }
    if (is_ok) params.push_back(std::move(p));
  }
  if (!errors.empty()) throw InputError(std::move(errors));
  return params;
}

std::vector<std::int64_t> sweep_seeds(const SweepOptions& o) {
  if (o.seeds > 0 && !o.seed_list.empty())
    throw InputError(fmt::format("--seeds {} and --seed-list: expected only one of them", o.seeds));
  std::vector<std::int64_t> seeds = o.seed_list;
  if (seeds.empty()) {
    if (o.seeds <= 0) throw InputError("sweep: no seeds given: expected --seeds N (seeds 1..N) or --seed-list a,b,c");
    for (int s = 1; s <= o.seeds; ++s) seeds.push_back(s);
  }
  std::set<std::int64_t> seen;
  for (std::int64_t s : seeds) {
    if (s < 0) throw InputError(fmt::format("--seed-list: seed {} is negative: expected integers >= 0", s));
    if (!seen.insert(s).second)
      throw InputError(fmt::format("--seed-list: seed {} appears twice: expected distinct seeds", s));
  }
  return seeds;
}

// Keeps letters, digits and ._=+- ; anything else (/, spaces, quotes, brackets, commas) becomes '_'.
std::string safe_name(std::string_view text) {
  std::string out;
  for (char c : text)
    out += std::isalnum(static_cast<unsigned char>(c)) || std::strchr("._=+-", c) != nullptr ? c : '_';
  return out;
}

// Every member, point by point (the first --set key varies slowest), seeds within a point. A point's directory is
// its "key=value" pairs joined by "__" and made filesystem-safe (none without --set); when two points would get the
// same name or one is too long, every point gets a "pNNN_" prefix (and long names are cut), so names stay unique.
std::vector<Member> enumerate_members(const std::vector<Parameter>& params, const std::vector<std::int64_t>& seeds) {
  std::vector<std::vector<std::string>> points(1);
  for (const auto& p : params) {
    std::vector<std::vector<std::string>> next;
    for (const auto& point : points)
      for (const auto& v : p.values) {
        next.push_back(point);
        next.back().push_back(v);
      }
    points = std::move(next);
  }
  std::vector<std::string> names, labels;
  for (const auto& point : points) {
    std::vector<std::string> pairs, shown;
    for (std::size_t k = 0; k < params.size(); ++k) {
      pairs.push_back(safe_name(params[k].key + "=" + point[k]));
      shown.push_back(params[k].key + "=" + point[k]);
    }
    names.push_back(fmt::format("{}", fmt::join(pairs, "__")));
    labels.push_back(fmt::format("{}", fmt::join(shown, ", ")));
  }
  const std::set<std::string> distinct(names.begin(), names.end());
  const auto too_long = [](const std::string& n) { return n.size() > kMaxNameLength; };
  const bool prefixed = distinct.size() != names.size() || std::any_of(names.begin(), names.end(), too_long);
  if (prefixed) {
    const int width = static_cast<int>(std::to_string(points.size() - 1).size());
    for (std::size_t i = 0; i < names.size(); ++i)
      names[i] = fmt::format("p{:0{}d}_{}", i, width, names[i]).substr(0, kMaxNameLength);
  }
  std::vector<Member> members;
  for (std::size_t i = 0; i < points.size(); ++i)
    for (std::int64_t seed : seeds) {
      Member m{i, seed, points[i], fs::path(names[i]) / fmt::format("seed_{}", seed), {}};
      if (names[i].empty()) m.dir = fmt::format("seed_{}", seed);
      m.label = labels[i].empty() ? fmt::format("seed {}", seed) : fmt::format("{}, seed {}", labels[i], seed);
      members.push_back(std::move(m));
    }
  return members;
}

std::vector<std::string> member_sets(const std::vector<Parameter>& params, const Member& m) {
  std::vector<std::string> sets;
  for (std::size_t k = 0; k < params.size(); ++k) sets.push_back(params[k].key + "=" + m.values[k]);
  sets.push_back(fmt::format("run.seed={}", m.seed));
  return sets;
}

// Loads every member's scenario exactly as its `sedem run` will (file + its --set list) and places the particles of
// each point once, so that bad input stops the sweep before anything starts. Identical messages (the same bad value
// in every member) are reported once; warnings are printed once.
void validate_members(const fs::path& file, const std::vector<Parameter>& params, const std::vector<Member>& members) {
  std::vector<std::string> errors, warnings;
  std::set<std::string> seen_errors, seen_warnings;
  std::set<std::size_t> placed;
  for (const Member& m : members) {
    try {
      LoadResult r = load_scenario(file.string(), member_sets(params, m));
      for (auto& w : r.warnings)
        if (seen_warnings.insert(w).second) warnings.push_back(std::move(w));
      if (placed.insert(m.point).second) {
        try {
          build_particles(r.scenario);
        } catch (const InputError& e) {
          for (const auto& msg : e.messages()) errors.push_back(fmt::format("member {}: {}", m.label, msg));
        }
      }
    } catch (const InputError& e) {
      for (const auto& msg : e.messages())
        if (seen_errors.insert(msg).second) errors.push_back(msg);
    }
  }
  for (const auto& w : warnings) fmt::print(stderr, "sedem: warning: {}\n", w);
  if (!errors.empty()) throw InputError(std::move(errors));
}

Json make_definition(const fs::path& scenario, const std::string& text, const std::vector<Parameter>& params,
                     const std::vector<std::int64_t>& seeds) {
  Json d;
  d["scenario"] = scenario.string();
  d["scenario_text"] = text;
  Json ps = Json::array();
  for (const auto& p : params) ps.push_back(Json{{"key", p.key}, {"values", p.values}});
  d["parameters"] = ps;
  d["seeds"] = seeds;
  return d;
}

// What differs between two definitions, for the refusal message.
std::string definition_difference(const Json& old_def, const Json& new_def) {
  std::vector<std::string> what;
  auto differs = [&](const char* key) { return !old_def.contains(key) || old_def[key] != new_def[key]; };
  if (differs("scenario")) what.push_back("another scenario file");
  else if (differs("scenario_text")) what.push_back("the scenario file has changed since");
  if (differs("parameters")) what.push_back("other --set lists");
  if (differs("seeds")) what.push_back("other seeds");
  return what.empty() ? "another definition" : fmt::format("{}", fmt::join(what, ", "));
}

struct DirPlan {
  bool resume = false;      // DIR holds this very sweep
  bool remove_old = false;  // DIR holds another sweep and --force replaces it
};

// The output directory rules: a new or empty directory starts the sweep; one holding this sweep resumes it; one
// holding another sweep is refused unless --force (then replaced); any other non-empty directory is refused unless
// --force (then used as it is: nothing in it is removed, and members start with `run --force`).
DirPlan check_sweep_dir(const fs::path& dir, const Json& definition, bool force) {
  if (!fs::exists(dir)) return {};
  if (!fs::is_directory(dir)) throw InputError(fmt::format("--output {}: exists and is not a directory", dir.string()));
  if (fs::is_empty(dir)) return {};
  const fs::path file = dir / kDefinitionFile;
  if (!fs::exists(file)) {
    if (force) return {};
    throw InputError(fmt::format("--output {}: directory is not empty and holds no sweep (no {}); choose another "
                                 "directory, or pass --force to run the sweep in it",
                                 dir.string(), kDefinitionFile));
  }
  Json old;
  try {
    old = Json::parse(read_text(file));
  } catch (const Json::exception&) {
    if (force) return {.resume = false, .remove_old = true};
    throw InputError(fmt::format("--output {}: {} cannot be read; pass --force to replace the sweep there",
                                 dir.string(), file.string()));
  }
  const Json old_def = old.contains("definition") ? old["definition"] : Json::object();
  if (old_def == definition) return {.resume = true, .remove_old = false};
  if (force) return {.resume = false, .remove_old = true};
  throw InputError(fmt::format("--output {}: holds a sweep of another definition ({}); pass --force to replace it "
                               "(its members are deleted), or choose another directory",
                               dir.string(), definition_difference(old_def, definition)));
}

volatile std::sig_atomic_t g_sweep_signal = 0;
extern "C" void on_sweep_signal(int sig) { g_sweep_signal = sig; }

// SIGINT/SIGTERM set a flag while the members run (the sweep stops starting members and passes the signal on to
// the running ones, which checkpoint); the previous handlers come back at the end.
class StopSignals {
 public:
  StopSignals() {
    g_sweep_signal = 0;
    struct sigaction sa {};
    sa.sa_handler = on_sweep_signal;
    sigemptyset(&sa.sa_mask);
    sigaction(SIGINT, &sa, &old_int_);
    sigaction(SIGTERM, &sa, &old_term_);
  }
  ~StopSignals() {
    sigaction(SIGINT, &old_int_, nullptr);
    sigaction(SIGTERM, &old_term_, nullptr);
  }
  StopSignals(const StopSignals&) = delete;
  StopSignals& operator=(const StopSignals&) = delete;

 private:
  struct sigaction old_int_ {}, old_term_ {};
};

// Starts `exe args...` with stdout and stderr appended to `log`; returns the pid. Throws RuntimeError when the
// process cannot be created.
pid_t spawn(const fs::path& exe, const std::vector<std::string>& args, const fs::path& log) {
  std::vector<std::string> all{exe.string()};
  all.insert(all.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& a : all) argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 1, log.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
  posix_spawn_file_actions_adddup2(&actions, 1, 2);
  pid_t pid = -1;
  const int rc = posix_spawn(&pid, exe.c_str(), &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (rc != 0) throw RuntimeError(fmt::format("cannot start {}: {}", exe.string(), std::strerror(rc)));
  return pid;
}

std::string describe_status(int wstatus) {
  if (WIFEXITED(wstatus)) {
    const int code = WEXITSTATUS(wstatus);
    const char* meaning = code == 1   ? " (a fault during the run)"
                          : code == 2 ? " (bad input or a refused output directory)"
                          : code == 3 ? " (interrupted; checkpoint kept)"
                                      : "";
    return fmt::format("exit status {}{}", code, meaning);
  }
  if (WIFSIGNALED(wstatus))
    return fmt::format("killed by signal {} ({})", WTERMSIG(wstatus), strsignal(WTERMSIG(wstatus)));
  return fmt::format("wait status {}", wstatus);
}

// The last lines of a member's log, indented, for a failure report.
std::string log_tail(const fs::path& log, std::size_t lines) {
  const std::string text = read_text(log);
  std::vector<std::string> all;
  std::stringstream ss(text);
  for (std::string line; std::getline(ss, line);) all.push_back(line);
  std::string out;
  for (std::size_t i = all.size() > lines ? all.size() - lines : 0; i < all.size(); ++i) out += "    " + all[i] + "\n";
  return out;
}

// A text cell: as is, or quoted (a quote doubled) when it holds a comma, a quote, a line break or edge spaces.
std::string csv_cell(const std::string& s) {
  const bool quote = s.find_first_of(",\"\r\n") != std::string::npos ||
                     (!s.empty() && (s.front() == ' ' || s.back() == ' '));
  if (!quote) return s;
  std::string out = "\"";
  for (char c : s) out += c == '"' ? std::string("\"\"") : std::string(1, c);
  return out + "\"";
}

// Text cells, then numbers formatted by io::csv_row.
std::string mixed_row(const std::vector<std::string>& cells, const std::vector<double>& numbers) {
  std::string row = fmt::format("{}", fmt::join(cells, ","));
  if (numbers.empty()) return row + "\n";
  return (cells.empty() ? "" : row + ",") + io::csv_row(numbers);
}

// The numbers that sweep.csv takes from a member's summary.json: every numeric entry of "final" in its order, then
// wall_seconds and mean_dt of the top level.
std::vector<std::pair<std::string, double>> summary_numbers(const Json& summary) {
  std::vector<std::pair<std::string, double>> out;
  if (summary.contains("final") && summary["final"].is_object())
    for (const auto& [key, value] : summary["final"].items())
      if (value.is_number()) out.emplace_back(key, value.get<double>());
  for (const char* key : {"wall_seconds", "mean_dt"})
    if (summary.contains(key) && summary[key].is_number()) out.emplace_back(key, summary[key].get<double>());
  return out;
}

// Writes sweep.csv (one row per finished member) and ensemble.csv (one row per point: n and the mean, sample std
// and 95 % confidence half-width of every numeric column over the point's finished seeds).
void write_aggregates(const fs::path& dir, const std::vector<Parameter>& params, const std::vector<Member>& members,
                      const std::map<std::size_t, std::vector<std::pair<std::string, double>>>& finished,
                      std::size_t point_count) {
  std::vector<std::string> columns;  // union over members, in order of first appearance
  for (const auto& [index, numbers] : finished)
    for (const auto& [key, value] : numbers)
      if (std::find(columns.begin(), columns.end(), key) == columns.end()) columns.push_back(key);
  auto value_of = [](const std::vector<std::pair<std::string, double>>& numbers, const std::string& key) {
    const auto it = std::find_if(numbers.begin(), numbers.end(), [&](const auto& kv) { return kv.first == key; });
    return it == numbers.end() ? std::optional<double>() : std::optional<double>(it->second);
  };

  std::vector<std::string> header;
  for (const auto& p : params) header.push_back(p.key);
  header.insert(header.end(), {"seed", "member"});
  header.insert(header.end(), columns.begin(), columns.end());
  std::string sweep_csv = io::csv_header(header);
  for (const auto& [index, numbers] : finished) {
    const Member& m = members[index];
    std::vector<std::string> cells;
    for (const auto& v : m.values) cells.push_back(csv_cell(v));
    cells.push_back(std::to_string(m.seed));
    cells.push_back(csv_cell(m.dir.generic_string()));
    std::vector<double> row;
    for (const auto& c : columns) row.push_back(value_of(numbers, c).value_or(kNaN));
    sweep_csv += mixed_row(cells, row);
  }
  io::write_file_atomic(dir / "sweep.csv", sweep_csv);

  header.assign({});
  for (const auto& p : params) header.push_back(p.key);
  header.push_back("n");
  for (const auto& c : columns)
    for (const char* suffix : {"_mean", "_std", "_ci95"}) header.push_back(c + suffix);
  std::string ensemble_csv = io::csv_header(header);
  for (std::size_t point = 0; point < point_count; ++point) {
    const Member* first = nullptr;
    std::vector<const std::vector<std::pair<std::string, double>>*> rows;
    for (const auto& [index, numbers] : finished)
      if (members[index].point == point) rows.push_back(&numbers);
    for (const auto& m : members)
      if (m.point == point) {
        first = &m;
        break;
      }
    std::vector<std::string> cells;
    for (const auto& v : first->values) cells.push_back(csv_cell(v));
    std::vector<double> numbers{static_cast<double>(rows.size())};
    for (const auto& c : columns) {
      std::vector<double> values;  // the members that report this column
      for (const auto* r : rows)
        if (const auto v = value_of(*r, c)) values.push_back(*v);
      const EnsembleStats s = ensemble_stats(values);
      numbers.insert(numbers.end(), {s.mean, s.std, s.ci95});
    }
    ensemble_csv += mixed_row(cells, numbers);
  }
  io::write_file_atomic(dir / "ensemble.csv", ensemble_csv);
}

enum class Action { skip, resume, start };

}  // namespace

std::vector<std::string> split_set_values(std::string_view list) {
  std::vector<std::string> values;
  int depth = 0;
  char quote = 0;
  std::size_t start = 0;
  for (std::size_t i = 0; i < list.size(); ++i) {
    const char c = list[i];
    if (quote) {
      if (c == '\\' && quote == '"') ++i;  // an escaped character inside a basic string
      else if (c == quote) quote = 0;
    } else if (c == '"' || c == '\'') {
      quote = c;
    } else if (c == '[' || c == '{') {
      ++depth;
    } else if ((c == ']' || c == '}') && depth > 0) {
      --depth;
    } else if (c == ',' && depth == 0) {
      values.push_back(trim(list.substr(start, i - start)));
      start = i + 1;
    }
  }
  values.push_back(trim(list.substr(start)));
  return values;
}

double student_t95(int dof) {
  // t_{0.975, dof}, dof = 1..30.
  static constexpr std::array<double, 30> t = {12.7062, 4.3027, 3.1824, 2.7764, 2.5706, 2.4469, 2.3646, 2.3060,
                                               2.2622,  2.2281, 2.2010, 2.1788, 2.1604, 2.1448, 2.1314, 2.1199,
                                               2.1098,  2.1009, 2.0930, 2.0860, 2.0796, 2.0739, 2.0687, 2.0639,
                                               2.0595,  2.0555, 2.0518, 2.0484, 2.0452, 2.0423};
  if (dof < 1) return kNaN;
  return dof <= 30 ? t[static_cast<std::size_t>(dof - 1)] : 1.96;
}

EnsembleStats ensemble_stats(std::span<const double> values) {
  const std::size_t n = values.size();
  if (n == 0) return {kNaN, kNaN, kNaN};
  double sum = 0;
  for (double v : values) sum += v;
  const double mean = sum / static_cast<double>(n);
  if (n == 1) return {mean, kNaN, kNaN};
  double squares = 0;
  for (double v : values) squares += (v - mean) * (v - mean);
  const double sd = std::sqrt(squares / static_cast<double>(n - 1));
  return {mean, sd, student_t95(static_cast<int>(n - 1)) * sd / std::sqrt(static_cast<double>(n))};
}

fs::path self_executable(const char* argv0) {
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec && !exe.empty()) return exe;
  const fs::path given = argv0 ? fs::path(argv0) : fs::path("sedem");
  return given.has_parent_path() ? fs::absolute(given) : given;
}

int run_sweep(const SweepOptions& o) {
  const auto sweep_start = std::chrono::steady_clock::now();
  // 1. The definition and every member's scenario, validated before anything is written.
  const std::vector<Parameter> params = parse_parameters(o.sets);
  const std::vector<std::int64_t> seeds = sweep_seeds(o);
  if (o.jobs < 1) throw InputError(fmt::format("--jobs {}: expected an integer >= 1", o.jobs));
  if (o.threads_per_job < 0)
    throw InputError(fmt::format("--threads-per-job {}: expected an integer >= 1", o.threads_per_job));
  if (o.output_dir.empty()) throw InputError("sweep: no --output DIR given: expected the sweep directory");
  std::error_code ec;
  if (!fs::is_regular_file(o.scenario_file, ec))
    throw InputError(fmt::format("{}: cannot read the scenario file: no such file", o.scenario_file.string()));
  const fs::path scenario = fs::weakly_canonical(fs::absolute(o.scenario_file));
  const std::vector<Member> members = enumerate_members(params, seeds);
  const std::size_t point_count = members.size() / seeds.size();
  validate_members(scenario, params, members);
  const Json definition = make_definition(scenario, read_text(scenario), params, seeds);
  const fs::path dir = fs::absolute(o.output_dir);
  const DirPlan plan = check_sweep_dir(dir, definition, o.force);

  // 2. The sweep directory: sweep.json first, so that an interrupted sweep is recognised and resumed.
  if (plan.remove_old) fs::remove_all(dir);
  fs::create_directories(dir, ec);
  if (ec) throw RuntimeError(fmt::format("cannot create the sweep directory {}: {}", dir.string(), ec.message()));
  if (!plan.resume) {
    Json j;
    j["sedem_version"] = SEDEM_VERSION;
    j["definition"] = definition;
    Json list = Json::array();
    for (const Member& m : members) {
      Json parameters = Json::object();
      for (std::size_t k = 0; k < params.size(); ++k) parameters[params[k].key] = m.values[k];
      list.push_back(Json{{"dir", m.dir.generic_string()}, {"seed", m.seed}, {"parameters", parameters}});
    }
    j["members"] = list;
    io::write_file_atomic(dir / kDefinitionFile, j.dump(2) + "\n");
  }

  // 3. What each member needs: a resumed sweep skips finished members and continues checkpointed ones.
  std::vector<Action> actions(members.size(), Action::start);
  std::size_t to_skip = 0, to_resume = 0;
  if (plan.resume)
    for (std::size_t i = 0; i < members.size(); ++i) {
      if (fs::exists(dir / members[i].dir / "summary.json")) {
        actions[i] = Action::skip;
        ++to_skip;
      } else if (fs::exists(dir / members[i].dir / "checkpoint.h5")) {
        actions[i] = Action::resume;
        ++to_resume;
      }
    }
  const std::size_t to_run = members.size() - to_skip;
  const int jobs = static_cast<int>(std::max<std::size_t>(1, std::min<std::size_t>(o.jobs, to_run)));
  const int threads = o.threads_per_job > 0 ? o.threads_per_job : std::max(1, omp_get_num_procs() / jobs);
  fmt::print(stderr, "sweep: {} ({} x {}), {} x {}\n", plural(members.size(), "member"), plural(point_count, "point"),
             plural(seeds.size(), "seed"), plural(static_cast<std::size_t>(jobs), "job"),
             plural(static_cast<std::size_t>(threads), "thread"));
  if (plan.resume)
    fmt::print(stderr, "sweep: resuming {}: {} finished (skipped), {} to continue from a checkpoint, {} to start\n",
               dir.string(), to_skip, to_resume, to_run - to_resume);

  // 4. The members, `jobs` at a time, as child processes of this binary.
  std::map<std::size_t, std::vector<std::pair<std::string, double>>> finished;
  std::vector<std::string> failures;
  const std::size_t total = members.size();
  auto log_of = [&](const Member& m) { return dir / (m.dir.generic_string() + ".log"); };
  auto finish_member = [&](std::size_t i) -> bool {  // reads summary.json; false if it cannot be read
    try {
      finished[i] = summary_numbers(Json::parse(read_text(dir / members[i].dir / "summary.json")));
      return true;
    } catch (const Json::exception& e) {
      failures.push_back(fmt::format("member {}/{} ({}): {}: cannot be read: {}", i + 1, total, members[i].label,
                                     (dir / members[i].dir / "summary.json").string(), e.what()));
      fmt::print(stderr, "sweep: {}\n", failures.back());
      return false;
    }
  };
  std::deque<std::pair<std::size_t, Action>> queue;
  for (std::size_t i = 0; i < members.size(); ++i) {
    if (actions[i] == Action::skip) {
      fmt::print(stderr, "sweep: member {}/{} skipped (finished before): {}\n", i + 1, total, members[i].label);
      finish_member(i);
    } else {
      queue.emplace_back(i, actions[i]);
    }
  }
  struct Job {
    std::size_t member;
    Action action;
    std::chrono::steady_clock::time_point start;
  };
  std::map<pid_t, Job> running;
  std::size_t ran = 0;
  const StopSignals signals;
  int forwarded = 0;
  auto launch = [&](std::size_t i, Action action) {
    const Member& m = members[i];
    const fs::path member_dir = dir / m.dir, log = log_of(m);
    std::vector<std::string> args;
    if (action == Action::resume) {
      args = {"resume", member_dir.string()};
    } else {
      args = {"run", scenario.string()};
      for (const auto& s : member_sets(params, m)) args.insert(args.end(), {"--set", s});
      args.insert(args.end(), {"--output", member_dir.string(), "--force"});
    }
    args.insert(args.end(), {"--threads", std::to_string(threads), "--quiet"});
    fmt::print(stderr, "sweep: member {}/{} {}: {}\n", i + 1, total,
               action == Action::resume ? "continued from its checkpoint" : "started", m.label);
    try {
      fs::create_directories(log.parent_path());
      running[spawn(o.executable, args, log)] = Job{i, action, std::chrono::steady_clock::now()};
    } catch (const std::exception& e) {
      failures.push_back(
          fmt::format("member {}/{} ({}): {}: {}", i + 1, total, m.label, member_dir.string(), e.what()));
      fmt::print(stderr, "sweep: {}\n", failures.back());
    }
  };
  while (!queue.empty() || !running.empty()) {
    while (g_sweep_signal == 0 && !queue.empty() && running.size() < static_cast<std::size_t>(jobs)) {
      const auto [i, action] = queue.front();
      queue.pop_front();
      launch(i, action);
    }
    if (running.empty()) break;
    // Polling keeps the signal check free of races with the wait (at most 50 ms late for a member).
    int wstatus = 0;
    const pid_t pid = waitpid(-1, &wstatus, WNOHANG);
    if (pid <= 0) {
      if (g_sweep_signal != 0 && forwarded != g_sweep_signal) {
        forwarded = g_sweep_signal;
        for (const auto& [child, job] : running) ::kill(child, forwarded);
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
      continue;
    }
    const auto it = running.find(pid);
    if (it == running.end()) continue;
    const Job job = it->second;
    running.erase(it);
    const Member& m = members[job.member];
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - job.start).count();
    if (WIFEXITED(wstatus) && WEXITSTATUS(wstatus) == 0) {
      ++ran;
      fmt::print(stderr, "sweep: member {}/{} finished in {:.1f} s: {}\n", job.member + 1, total, wall, m.label);
      std::error_code size_ec;  // an empty log (a quiet run without warnings) is not kept
      if (finish_member(job.member) && fs::file_size(log_of(m), size_ec) == 0 && !size_ec)
        fs::remove(log_of(m), size_ec);
      continue;
    }
    // A checkpoint that resume refuses (the run ended but its summary was never written) is started afresh.
    if (job.action == Action::resume && WIFEXITED(wstatus) && WEXITSTATUS(wstatus) == 2 && g_sweep_signal == 0) {
      fmt::print(stderr, "sweep: member {}/{}: its checkpoint cannot be continued (see {}); starting it again\n",
                 job.member + 1, total, log_of(m).string());
      queue.emplace_front(job.member, Action::start);
      continue;
    }
    // Stopping: a member exits with kInterruptedStatus after its checkpoint, or dies of a second copy of the signal
    // (the terminal's and ours) once it has restored the default handler; its last complete checkpoint is kept.
    const bool stopped = (WIFEXITED(wstatus) && WEXITSTATUS(wstatus) == kInterruptedStatus) ||
                         (WIFSIGNALED(wstatus) && (WTERMSIG(wstatus) == SIGINT || WTERMSIG(wstatus) == SIGTERM));
    if (g_sweep_signal != 0 && stopped) {
      fmt::print(stderr, "sweep: member {}/{} interrupted after {:.1f} s (its last checkpoint is kept): {}\n",
                 job.member + 1, total, wall, m.label);
      continue;
    }
    failures.push_back(fmt::format("member {}/{} ({}) failed after {:.1f} s with {}: {} (log {})", job.member + 1,
                                   total, m.label, wall, describe_status(wstatus), (dir / m.dir).string(),
                                   log_of(m).string()));
    fmt::print(stderr, "sweep: {}\n{}", failures.back(), log_tail(log_of(m), 8));
  }

  // 5. The aggregates, over the finished members (also those skipped).
  write_aggregates(dir, params, members, finished, point_count);
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - sweep_start).count();
  fmt::print(stderr, "sweep: {:.1f} s: {} finished ({} run now, {} skipped), {} failed, {} not run; {} and {}\n", wall,
             finished.size(), ran, to_skip, failures.size(), total - finished.size() - failures.size(),
             (dir / "sweep.csv").string(), (dir / "ensemble.csv").string());
  if (g_sweep_signal != 0) {
    fmt::print(stderr, "sweep: {}: run the same command again to continue the sweep\n",
               g_sweep_signal == SIGINT ? "interrupted" : "terminated");
    return kInterruptedStatus;
  }
  if (!failures.empty()) {
    fmt::print(stderr, "sweep: {} failed:\n", plural(failures.size(), "member"));
    for (const auto& f : failures) fmt::print(stderr, "  {}\n", f);
    return 1;
  }
  return 0;
}

}  // namespace sedem::app
