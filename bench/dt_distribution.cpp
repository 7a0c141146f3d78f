// dt_distribution — how far apart the stable time steps of individual particles are during a run, and what a
// multi-rate (block, power-of-two) integrator could gain from it (docs/design/multirate.md).
//
// Builds a System from a scenario file (as `sedem run` does), steps it with the engine's own (global) dt, and at
// sample times computes for every particle i its own stable step from the criteria of PHYSICS.md §9 applied to i
// alone:
//   collision  k_c t_c over the pairs of i's Verlet row and the planes within the skin, with the pair's own m* and
//              k_H and v_c = |v_i - v_j| + |a_i - a_j| dt_i for a pair (the relative speed bounds the approach speed
//              whatever the normal turns to) and max(0, -v_i.n) + max(0, -a_i.n) dt_i for a plane (fixed point in
//              dt_i, as the engine does globally with v_c = 2 max|v - v_l| + max|a| dt);
//   stiffness  c_s sqrt(m_i / sum over i's contacts of (k_n + k_t)), k_n = 1.5 k_H delta^1/2, k_t = 8 G* sqrt(R* delta)
//              where the contact has friction;
//   drag       drag_fraction tau_i, tau_i = m_i / (6 pi mu(C) r_i);
//   motion     the engine's guard: 0.1 skin per step at i's own |v - v_l| and |a|.
// Writes PREFIX_hist.csv (per sample time: particles per power-of-two level and binding criterion, level L meaning
// dt_i in [2^L dt, 2^(L+1) dt) with dt the engine's global step at that time) and PREFIX_summary.csv (per sample:
// the binding criteria, and the work per simulated second of single-rate and multi-rate schemes, see below; the
// ideal work and the smallest dt split by binding criterion class (collision, stiffness, free = drag or motion), so
// that a run at a softened E can be rescaled to another E: dt_coll ~ E^-2/5, dt_stat ~ E^-1/3 at a given load).
//
// Work models (per simulated second; dt_0 = min_i dt_i, the finest level; h_i = dt_0 2^min(L0_i, lmax) with
// L0_i = floor(log2(dt_i / dt_0))):
//   ideal     sum_i 1/dt_i  against N/dt_0 (every particle at its own step, no blocking, no overhead);
//   blocked   sum_i 1/h_i   against N/dt_0;
//   realistic sum_i f c_p/h_i + sum_pairs f (c_e + c_c [touching]) / min(h_i, h_j) + mixed pairs c_pred/min(h)
//             + c_sync/dt_0 (fixed cost of every finest sub-step) + c_b N/h_block (level assignment per block),
//             against (N c_p + pairs c_e + contacts c_c) / dt_0 and / dt_engine; the costs are options, and the
//             summary has the parts (cost_multi_direct is the first three terms without f) to try other values.
//
// usage: sedem_dt_distribution SCENARIO --out PREFIX [--set key=value]... [--until T] [--interval T] [--threads N]

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <CLI/CLI.hpp>

#include "core/error.hpp"
#include "integrate/system.hpp"
#include "physics/contact/effective.hpp"
#include "scenario/build_system.hpp"
#include "scenario/insertion.hpp"
#include "scenario/loader.hpp"
#include "parallel/team.hpp"

namespace {

using namespace sedem;
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kPi = 3.141592653589793;
constexpr int kLevelLow = -8, kLevelHigh = 24;  // histogram range (levels outside are clamped into the end bins)

struct CostModel {
  double particle = 30e-9;  // c_p: per particle and step (body force, drag, walls, two half-kicks, drift) [s]
  double entry = 4e-9;      // c_e: per Verlet pair and evaluation (distance check from both rows) [s]
  double contact = 80e-9;   // c_c: per touching contact and evaluation (the contact law from both rows) [s]
  double indirect = 1.3;    // f: factor on the above for level-sorted (indirect) access
  double predict = 5e-9;    // c_pred: per mixed-level pair and fine sub-step (drifted position of the coarse one) [s]
  double sync = 1e-6;       // c_sync: fixed cost of one finest sub-step (loop starts, reductions) [s]
  double block = 20e-9;     // c_b: per particle and block (re-evaluating its level) [s]
};

// Material constants of one contact type, from the scenario (PHYSICS.md §3).
struct ContactType {
  double k_hertz = 0;  // k_H [N/m^1.5]
  double k_shear = 0;  // 8 G* sqrt(R*) [N/m^1.5] (0 without friction)
  double m_eff = 0;    // m* [kg]
};

class Analyzer {
 public:
  Analyzer(const Scenario& s, const System& sys, CostModel cost, int lmax)
      : s_(s), sys_(sys), cost_(cost), lmax_(lmax) {}

  void sample(std::FILE* hist, std::FILE* summary) {
    const Particles& p = sys_.particles();
    const neighbor::PairList& list = sys_.pairs();
    const Box& box = sys_.box();
    const std::size_t n = p.size();
    const double skin = sys_.skin(), mu = sys_.viscosity(), vl = s_.fluid_velocity_z;

    // Stiffness sum per particle from its touching contacts, and which particles touch anything.
    std::vector<double> stiff(n, 0.0);
    std::vector<std::uint8_t> touching(n, 0);
    std::int64_t pair_contacts = 0, wall_contacts = 0;
    sys_.for_each_contact([&](const ContactRecord& c) {
      const double sd = std::sqrt(c.overlap);
      if (c.j >= 0) {
        const ContactType t = pair_type(c.i, static_cast<std::size_t>(c.j));
        const double k = (1.5 * t.k_hertz + t.k_shear) * sd;
        stiff[c.i] += k;
        stiff[static_cast<std::size_t>(c.j)] += k;
        touching[c.i] = touching[static_cast<std::size_t>(c.j)] = 1;
        ++pair_contacts;
      } else {
        const ContactType t = wall_type(c.i, c.wall);
        stiff[c.i] += (1.5 * t.k_hertz + t.k_shear) * sd;
        touching[c.i] = 1;
        ++wall_contacts;
      }
    });

    std::vector<double> dt(n), speeds(n), accels(n);
    std::vector<int> criterion(n);  // the binding one: 0 collision, 1 stiffness, 2 drag, 3 motion
    std::array<std::int64_t, 4> binding{};
    const bool side_walls = s_.lateral != "periodic";
    for (std::size_t i = 0; i < n; ++i) {
      const double m = p.mass[i], r = p.radius[i];
      const double ax = p.fx[i] / m, ay = p.fy[i] / m, az = p.fz[i] / m;
      const double wx = p.vx[i], wy = p.vy[i], wz = p.vz[i] - vl;
      const double stiffness = stiff[i] > 0 ? s_.stiffness_fraction * std::sqrt(m / stiff[i]) : kInf;
      const double drag = mu > 0 ? s_.drag_fraction * m / (6 * kPi * mu * r) : kInf;
      const double speed = std::sqrt(wx * wx + wy * wy + wz * wz), accel = std::sqrt(ax * ax + ay * ay + az * az);
      speeds[i] = speed;
      accels[i] = accel;
      const double reach = 0.1 * skin;
      const double motion = std::min(speed > 0 ? reach / speed : kInf, accel > 0 ? std::sqrt(2 * reach / accel) : kInf);
      double bound = std::min({stiffness, drag, motion});
      double collision = kInf;
      // The pair's k_c t_c at v_c = approach + rel_accel h, iterated from h = the other criteria's bound (v_c grows
      // with h, so starting from above is conservative). The criterion is the last t_c itself, not capped by the
      // bound, so that it counts as binding only where it is the smaller one.
      auto collide = [&](double approach, double rel_accel, const ContactType& t) {
        if (approach <= 0 && rel_accel <= 0) return;
        double h = std::isfinite(bound) ? bound : 1.0, tc = kInf;
        for (int it = 0; it < 4; ++it) {
          const double vc = std::max(approach, 0.0) + rel_accel * h;
          if (vc <= 0) return;
          // t_c = 2.9432 delta_max / v_c with delta_max = (5 m* v_c^2 / (4 k_H))^2/5, written without v_c^2 (which
          // underflows for the tiny relative speeds of a bed at rest and would give t_c = 0).
          tc = s_.collision_fraction * 2.9432 * std::pow(5 * t.m_eff / (4 * t.k_hertz), 0.4) * std::pow(vc, -0.2);
          h = std::min(h, tc);
        }
        collision = std::min(collision, tc);
      };
      for (std::uint32_t k = list.offsets[i]; k < list.offsets[i + 1]; ++k) {
        const std::uint32_t j = list.neighbors[k];
        const double dx = wrap_delta(p.x[i] - p.x[j], box), dy = wrap_delta(p.y[i] - p.y[j], box), dz = p.z[i] - p.z[j];
        const double dist = std::sqrt(dx * dx + dy * dy + dz * dz);
        if (!(dist > 0)) continue;
        // The relative speed bounds the approach speed whatever the normal turns to within the step.
        const double ux = p.vx[i] - p.vx[j], uy = p.vy[i] - p.vy[j], uz = p.vz[i] - p.vz[j];
        const double bx = ax - p.fx[j] / p.mass[j], by = ay - p.fy[j] / p.mass[j], bz = az - p.fz[j] / p.mass[j];
        collide(std::sqrt(ux * ux + uy * uy + uz * uz), std::sqrt(bx * bx + by * by + bz * bz), pair_type(i, j));
      }
      // Planes within the skin: bottom (normal +z) and, with side walls, x = 0, W and y = 0, W.
      struct Plane {
        int wall;
        double dist, nx, ny, nz;
      };
      const double w = box.width;
      const Plane planes[5] = {{kBottom, p.z[i], 0, 0, 1},
                               {kXLow, p.x[i], 1, 0, 0},
                               {kXHigh, w - p.x[i], -1, 0, 0},
                               {kYLow, p.y[i], 0, 1, 0},
                               {kYHigh, w - p.y[i], 0, -1, 0}};
      for (int q = 0; q < (side_walls ? 5 : 1); ++q) {
        const Plane& pl = planes[q];
        if (pl.dist >= r + skin) continue;
        // A plane's normal is fixed: the normal components of velocity and acceleration are what approach it.
        const double approach = -(p.vx[i] * pl.nx + p.vy[i] * pl.ny + p.vz[i] * pl.nz);
        collide(approach, std::max(0.0, -(ax * pl.nx + ay * pl.ny + az * pl.nz)), wall_type(i, pl.wall));
      }
      dt[i] = std::min(bound, collision);
      if (!(dt[i] > 0) && warned_++ < 5)
        fmt::print(stderr,
                   "dt_distribution: particle {} at t = {:g} s: dt_i = {:g} (collision {:g}, stiffness {:g} from "
                   "sum k = {:g}, drag {:g}, motion {:g}), z = {:g}, |v| = {:g}, |a| = {:g}\n",
                   i, sys_.time(), dt[i], collision, stiffness, stiff[i], drag, motion, p.z[i], speed, accel);
      const double crit[4] = {collision, stiffness, drag, motion};
      criterion[i] = static_cast<int>(std::min_element(crit, crit + 4) - crit);
      ++binding[static_cast<std::size_t>(criterion[i])];
    }

    // Levels.
    const double dt_engine = sys_.dt();
    const double dt0 = *std::min_element(dt.begin(), dt.end());
    std::vector<int> level(n);
    // (level vs engine dt, binding criterion) -> (particles, touching)
    std::map<std::pair<int, int>, std::pair<std::int64_t, std::int64_t>> histogram;
    double ideal = 0, blocked = 0, sum_h_particles = 0;
    std::array<double, 3> ideal_by{}, dt_min_by{kInf, kInf, kInf};  // collision, stiffness, free (drag or motion)
    int top = 0;
    for (std::size_t i = 0; i < n; ++i) {
      const int rel = std::clamp(static_cast<int>(std::floor(std::log2(dt[i] / dt_engine))), kLevelLow, kLevelHigh);
      auto& bin = histogram[{rel, criterion[i]}];
      ++bin.first;
      bin.second += touching[i];
      const int cls = std::min(criterion[i], 2);
      ideal_by[cls] += 1.0 / dt[i];
      dt_min_by[cls] = std::min(dt_min_by[cls], dt[i]);
      level[i] = std::min(lmax_, std::max(0, static_cast<int>(std::floor(std::log2(dt[i] / dt0)))));
      top = std::max(top, level[i]);
      ideal += 1.0 / dt[i];
      blocked += 1.0 / (dt0 * std::ldexp(1.0, level[i]));
      sum_h_particles += cost_.indirect * cost_.particle / (dt0 * std::ldexp(1.0, level[i]));
    }
    double pair_work = 0, mixed_work = 0, single_pairs = 0;
    std::int64_t pairs = 0, mixed = 0, mixed_touching = 0;
    for (std::size_t i = 0; i < n; ++i) {
      for (std::uint32_t k = list.offsets[i]; k < list.offsets[i + 1]; ++k) {
        const std::uint32_t j = list.neighbors[k];
        if (j <= i) continue;  // each pair once
        const double dx = wrap_delta(p.x[i] - p.x[j], box), dy = wrap_delta(p.y[i] - p.y[j], box), dz = p.z[i] - p.z[j];
        const double touch = p.radius[i] + p.radius[j];
        const bool in_contact = dx * dx + dy * dy + dz * dz < touch * touch;
        const double per_eval = cost_.entry + (in_contact ? cost_.contact : 0.0);
        const double h = dt0 * std::ldexp(1.0, std::min(level[i], level[j]));
        pair_work += cost_.indirect * per_eval / h;
        single_pairs += per_eval;
        ++pairs;
        if (level[i] != level[j]) {
          ++mixed;
          mixed_touching += in_contact;
          mixed_work += cost_.predict / h;
        }
      }
    }
    const double walls = static_cast<double>(wall_contacts) * cost_.contact;
    double wall_work = 0;
    {  // wall contacts at the touching particle's level
      std::vector<std::int32_t> wall_count(n, 0);
      sys_.for_each_contact([&](const ContactRecord& c) {
        if (c.j < 0) ++wall_count[c.i];
      });
      for (std::size_t i = 0; i < n; ++i)
        wall_work += cost_.indirect * wall_count[i] * cost_.contact / (dt0 * std::ldexp(1.0, level[i]));
    }
    const double single_cost = (static_cast<double>(n) * cost_.particle + single_pairs + walls);
    const double sync_work = cost_.sync / dt0,
                 block_work = cost_.block * static_cast<double>(n) / (dt0 * std::ldexp(1.0, top));
    const double multi_cost = sum_h_particles + pair_work + wall_work + mixed_work + sync_work + block_work;
    const double nn = static_cast<double>(n);
    double zmean = 0, dt_sorted_median;
    for (std::size_t i = 0; i < n; ++i) zmean += p.z[i] / nn;
    {
      std::vector<double> sorted = dt;
      std::nth_element(sorted.begin(), sorted.begin() + static_cast<std::ptrdiff_t>(n / 2), sorted.end());
      dt_sorted_median = sorted[n / 2];
    }
    auto median = [](std::vector<double> v) {
      std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2), v.end());
      return v[v.size() / 2];
    };
    const double v_median = median(speeds), a_median = median(accels);
    const double a_max = *std::max_element(accels.begin(), accels.end());
    std::int64_t in_contact_particles = 0;
    for (auto t : touching) in_contact_particles += t;

    static const char* names[4] = {"collision", "stiffness", "drag", "motion"};
    for (const auto& [key, counts] : histogram)
      fmt::print(hist, "{:.9g},{},{},{},{}\n", sys_.time(), key.first, names[key.second], counts.first, counts.second);
    fmt::print(
        summary,
        "{:.9g},{},{},{:.6g},{:.6g},{:.6g},{},{},{},{},{},{},{},{},{},{},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},"
        "{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},"
        "{:.6g},{:.6g}\n",
        sys_.time(), sys_.steps(), n, dt_engine, dt0, dt_sorted_median, pair_contacts, wall_contacts,
        in_contact_particles, binding[0], binding[1], binding[2], binding[3], top, pairs, mixed, zmean, nn / dt_engine,
        nn / dt0, ideal, blocked, single_cost / dt_engine, single_cost / dt0, multi_cost,
        static_cast<double>(mixed_touching), ideal_by[0], ideal_by[1], ideal_by[2], dt_min_by[0], dt_min_by[1],
        dt_min_by[2], v_median, a_median, a_max, (sum_h_particles + pair_work + wall_work) / cost_.indirect, mixed_work,
        sync_work, block_work, cost_.indirect);
    std::fflush(hist);
    std::fflush(summary);
    last_ = {nn / dt0 / ideal, nn / dt0 / blocked, single_cost / dt0 / multi_cost, top};
  }

  struct Last {
    double ideal, blocked, realistic;
    int top;
  };
  Last last() const { return last_; }

  static const char* summary_header() {
    return "time,steps,particles,dt_engine,dt_min,dt_median,pair_contacts,wall_contacts,particles_in_contact,"
           "binding_collision,binding_stiffness,binding_drag,binding_motion,top_level,verlet_pairs,mixed_level_pairs,"
           "z_mean,work_engine,work_single_min,work_ideal,work_blocked,cost_single_engine,cost_single_min,cost_multi,"
           "mixed_level_contacts,work_ideal_collision,work_ideal_stiffness,work_ideal_free,dt_min_collision,"
           "dt_min_stiffness,dt_min_free,speed_median,accel_median,accel_max,cost_multi_direct,cost_multi_predict,"
           "cost_multi_sync,cost_multi_block,cost_indirect\n";
  }

 private:
  const Material& material(int species) const {
    return s_.species.empty() ? s_.material : s_.species[static_cast<std::size_t>(species)].material;
  }
  static double mix(double a, double b) { return a == b ? a : std::sqrt(a * b); }

  ContactType pair_type(std::size_t i, std::size_t j) const {
    const Particles& p = sys_.particles();
    const Material &a = material(p.species[i]), &b = material(p.species[j]);
    const double r_eff = physics::effective_radius(p.radius[i], p.radius[j]);
    ContactType t;
    t.k_hertz = physics::hertz_stiffness(
        physics::effective_youngs(a.youngs_modulus, a.poisson_ratio, b.youngs_modulus, b.poisson_ratio), r_eff,
        s_.hertz == "paper");
    if (mix(a.friction, b.friction) > 0)
      t.k_shear = 8 * physics::effective_shear(a.youngs_modulus, a.poisson_ratio, b.youngs_modulus, b.poisson_ratio) *
                  std::sqrt(r_eff);
    t.m_eff = physics::effective_mass(p.mass[i], p.mass[j]);
    return t;
  }

  ContactType wall_type(std::size_t i, int wall) const {
    const Particles& p = sys_.particles();
    const Material& a = material(p.species[i]);
    const double e = a.youngs_modulus, nu = a.poisson_ratio, r = p.radius[i];
    const double e_eff = s_.rigid_walls ? e / (1 - nu * nu) : physics::effective_youngs(e, nu, e, nu);
    const double g8 =
        s_.rigid_walls ? 8 * physics::shear_modulus(e, nu) / (2 - nu) : 8 * physics::effective_shear(e, nu, e, nu);
    const double friction = wall == kBottom ? s_.bottom_friction : wall <= kYHigh ? s_.side_wall_friction : a.friction;
    ContactType t;
    t.k_hertz = physics::hertz_stiffness(e_eff, r, s_.hertz == "paper");
    t.k_shear = friction > 0 ? g8 * std::sqrt(r) : 0.0;
    t.m_eff = p.mass[i];
    return t;
  }

  const Scenario& s_;
  const System& sys_;
  CostModel cost_;
  int lmax_;
  int warned_ = 0;
  Last last_{};
};

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"per-particle stable time steps of a run, as power-of-two level histograms (docs/design/multirate.md)"};
  std::string file, prefix;
  std::vector<std::string> sets;
  double until = -1, interval = -1;
  int threads = 0, lmax = 16;
  CostModel cost;
  app.add_option("scenario", file, "scenario file (TOML)")->required();
  app.add_option("--out", prefix, "output prefix: PREFIX_hist.csv, PREFIX_summary.csv")->required();
  app.add_option("--set", sets, "override a scenario key (repeatable)");
  app.add_option("--until", until, "simulated time to stop at [s] (default: run.duration)");
  app.add_option("--interval", interval, "sampling interval in simulated time [s] (default: until / 50)");
  app.add_option("--threads", threads, "OpenMP threads (default: all)");
  app.add_option("--lmax", lmax, "coarsest level of the blocked scheme (relative to the finest)");
  app.add_option("--cost-particle", cost.particle, "c_p [s]");
  app.add_option("--cost-entry", cost.entry, "c_e [s]");
  app.add_option("--cost-contact", cost.contact, "c_c [s]");
  app.add_option("--cost-indirect", cost.indirect, "f [1]");
  app.add_option("--cost-predict", cost.predict, "c_pred [s]");
  app.add_option("--cost-sync", cost.sync, "c_sync [s]");
  app.add_option("--cost-block", cost.block, "c_b [s]");
  CLI11_PARSE(app, argc, argv);
  try {
    if (threads > 0) parallel::set_threads(threads);
    auto loaded = load_scenario(file, sets);
    for (const auto& w : loaded.warnings) fmt::print(stderr, "dt_distribution: warning: {}\n", w);
    const Scenario s = std::move(loaded.scenario);
    if (until <= 0) until = s.duration;
    if (interval <= 0) interval = until / 50;
    System sys = build_system(s, build_particles(s));
    std::FILE* hist = std::fopen((prefix + "_hist.csv").c_str(), "w");
    std::FILE* summary = std::fopen((prefix + "_summary.csv").c_str(), "w");
    if (!hist || !summary) throw RuntimeError(fmt::format("cannot write {}_*.csv", prefix));
    std::fputs("time,level,criterion,particles,particles_in_contact\n", hist);
    std::fputs(Analyzer::summary_header(), summary);
    Analyzer analyzer(s, sys, cost, lmax);
    const auto t0 = std::chrono::steady_clock::now();
    double next = 0;
    while (true) {
      if (sys.time() >= next) {
        analyzer.sample(hist, summary);
        const auto l = analyzer.last();
        const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        fmt::print(stderr,
                   "dt_distribution: t = {:.4g} s  dt = {:.3g} s  speed-up ideal {:.3g}  blocked {:.3g}  "
                   "realistic {:.3g}  top level {}  ({:.0f} s wall)\n",
                   sys.time(), sys.dt(), l.ideal, l.blocked, l.realistic, l.top, wall);
        while (next <= sys.time()) next += interval;
      }
      if (sys.time() >= until) break;
      sys.step();
      if (!std::isfinite(sys.dt()) || sys.dt() <= 0) throw RuntimeError("the time step became non-finite");
    }
    std::fclose(hist);
    std::fclose(summary);
    fmt::print(stderr, "dt_distribution: wrote {}_hist.csv and {}_summary.csv ({} steps)\n", prefix, prefix,
               sys.steps());
    return 0;
  } catch (const std::exception& e) {
    fmt::print(stderr, "dt_distribution: {}\n", e.what());
    return 2;
  }
}
