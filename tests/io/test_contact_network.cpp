// The contact network output (app/contact_network.*): the contact VTP reproduces the engine's pair forces, its
// normal and tangential parts rebuild the force, the Love-Weber stresses sum to the branch-vector virial, and the
// planes are written as polygons.
#include <gtest/gtest.h>

#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "app/contact_network.hpp"
#include "core/random.hpp"
#include "core/units.hpp"
#include "io/vtk.hpp"
#include "scenario/build_system.hpp"
#include "validation/checks.hpp"
#include "vtp_reader.hpp"

namespace sedem {
namespace {
namespace fs = std::filesystem;

constexpr double kR = 5e-5;  // [m]

std::string read(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// A dense periodic lattice of slightly overlapping spheres with friction and adhesion, g = 0 and mu = 0, away from
// the floor, after some steps (the setup of Invariants.ContactForcesSumToZeroAndVisitorReproducesThem): every
// particle's force is the sum of its pair forces, and tangential damping is off, so the contact visitor's forces
// are the step's.
System lattice(int layers) {
  Scenario s = validation::base_scenario(kR);
  s.material.friction = 0.1;
  s.material.adhesion = 100;
  for (auto& sp : s.species) sp.material = s.material;
  s.bottom_friction = s.material.friction;
  s.bottom_adhesion = s.material.adhesion;
  s.g = 0;
  s.viscosity = 0;
  s.tangential_damping = 0;
  s.lateral = "periodic";
  const int m = 6;
  s.width = m * 2 * kR;
  Rng rng(3);
  Particles p;
  p.resize(static_cast<std::size_t>(m * m * layers));
  std::size_t i = 0;
  for (int c = 0; c < layers; ++c)
    for (int b = 0; b < m; ++b)
      for (int a = 0; a < m; ++a, ++i) {
        p.x[i] = kR + 2 * kR * a + rng.uniform(-1e-8, 1e-8);
        p.y[i] = kR + 2 * kR * b + rng.uniform(-1e-8, 1e-8);
        p.z[i] = 3 * kR + 2 * kR * c + rng.uniform(-1e-8, 1e-8);
        p.radius[i] = kR * (1 + rng.uniform(0, 4e-4));
        p.vx[i] = 1e-2 * rng.normal();
        p.vy[i] = 1e-2 * rng.normal();
        p.vz[i] = 1e-2 * rng.normal();
        p.id[i] = static_cast<std::int64_t>(i);
      }
  System sys = build_system(s, std::move(p));
  sys.set_fixed_dt(2e-9);
  for (int k = 0; k < 200; ++k) sys.step();
  return sys;
}

class ContactNetworkTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("sedem_contacts_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

TEST_F(ContactNetworkTest, PairForcesPerParticleMatchTheEngine) {
  const System sys = lattice(4);
  const app::ContactNetwork net = app::contact_network(sys, 1e-3);
  app::write_contacts(dir_ / "contacts.vtp", sys, net.contacts, {sys.time(), {}});
  const io::VtpReader r(read(dir_ / "contacts.vtp"));
  const auto i = r.decode<std::int64_t>("i"), j = r.decode<std::int64_t>("j"), wall = r.decode<std::int64_t>("wall");
  const auto force = r.decode<double>("force"), f_n = r.decode<double>("F_n"), f_t = r.decode<double>("F_t");
  const auto state = r.decode<std::int64_t>("state"), offsets = r.decode<std::int64_t>("offsets");
  const auto points = r.decode<double>("Points");
  const std::size_t contacts = i.size();
  ASSERT_EQ(static_cast<std::int64_t>(contacts), sys.contact_summary().pair_contacts) << "no plane is touched";
  ASSERT_EQ(force.size(), 3 * contacts);
  ASSERT_EQ(points.size(), 6 * contacts);
  ASSERT_EQ(offsets.size(), contacts);

  const Particles& q = sys.particles();
  const std::size_t n = q.size();
  std::vector<double> sum(3 * n, 0.0);
  double largest = 0;
  for (std::size_t c = 0; c < contacts; ++c) {
    ASSERT_GE(j[c], 0);
    const auto ic = static_cast<std::size_t>(i[c]), jc = static_cast<std::size_t>(j[c]);
    EXPECT_EQ(wall[c], -1);
    EXPECT_TRUE(state[c] == 0 || state[c] == 1) << state[c];
    for (int a = 0; a < 3; ++a) {
      sum[3 * ic + a] += force[3 * c + a];
      sum[3 * jc + a] -= force[3 * c + a];
      // The line starts at i's centre; F_n n + F_t is the force.
      EXPECT_EQ(points[6 * c + a], a == 0 ? q.x[ic] : a == 1 ? q.y[ic] : q.z[ic]);
    }
    const double dx = points[6 * c] - points[6 * c + 3], dy = points[6 * c + 1] - points[6 * c + 4],
                 dz = points[6 * c + 2] - points[6 * c + 5];
    const double d = std::sqrt(dx * dx + dy * dy + dz * dz), nv[3] = {dx / d, dy / d, dz / d};
    EXPECT_LT(d, q.radius[ic] + q.radius[jc]) << "the line joins touching centres (minimum image)";
    for (int a = 0; a < 3; ++a)
      EXPECT_NEAR(f_n[c] * nv[a] + f_t[3 * c + a], force[3 * c + a], 1e-12 * std::abs(f_n[c]));
    largest = std::max(largest, std::abs(f_n[c]));
  }
  EXPECT_GT(largest, 1e-4) << "contacts must carry force";
  // The engine sums each particle's pair forces in row order, the file's sum goes contact by contact: equal to
  // round-off of the largest contact force (1e-12 relative leaves 4 orders of magnitude above double round-off
  // for some 12 contacts per particle; a lost or doubled contact, a sign or a wrong j is of order 1).
  std::size_t loaded = 0;
  for (std::size_t k = 0; k < n; ++k) {
    const double engine[3] = {q.fx[k], q.fy[k], q.fz[k]};
    for (int a = 0; a < 3; ++a) EXPECT_NEAR(sum[3 * k + a], engine[a], 1e-12 * largest) << "particle " << k;
    loaded += std::abs(engine[0]) + std::abs(engine[1]) + std::abs(engine[2]) > 1e-3 * largest;
  }
  EXPECT_GT(loaded, n / 4) << "the particles must carry net force";
}

// sum_p V_p sigma_p = sum over pairs of f (x) (x_i - x_j): the arms (r - delta/2) n of the two particles add up
// to the branch vector; compression positive (a repulsive contact gives a positive trace).
TEST_F(ContactNetworkTest, LoveWeberStressesSumToTheBranchVirial) {
  const System sys = lattice(3);
  const app::ContactNetwork net = app::contact_network(sys, 1e-3);
  const Particles& q = sys.particles();
  ASSERT_EQ(net.stress.size(), 9 * q.size());
  double total[9] = {}, virial[9] = {}, scale = 0;
  for (std::size_t k = 0; k < q.size(); ++k)
    for (int c = 0; c < 9; ++c)
      total[c] += net.stress[9 * k + c] * 4.0 / 3.0 * units::pi * q.radius[k] * q.radius[k] * q.radius[k];
  sys.for_each_contact([&](const ContactRecord& c) {
    const double f[3] = {c.fx, c.fy, c.fz}, l[3] = {c.lx, c.ly, c.lz};
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) virial[3 * a + b] += f[a] * l[b];
    scale = std::max(scale, std::abs(c.normal) * std::sqrt(c.lx * c.lx + c.ly * c.ly + c.lz * c.lz));
  });
  ASSERT_GT(scale, 0);
  for (int c = 0; c < 9; ++c) EXPECT_NEAR(total[c], virial[c], 1e-9 * scale) << "component " << c;
}

// Two spheres pressed together along z without adhesion: compression is positive, sigma_zz = F_n (r - delta/2) / V
// on each, and nothing else.
TEST_F(ContactNetworkTest, CompressionIsPositive) {
  Scenario s = validation::base_scenario(kR);
  s.g = 0;
  s.viscosity = 0;
  const double c = 0.5 * s.width, gap = 2 * kR - 1e-7;  // overlap 1e-7 m
  System sys = build_system(s, validation::make_particles({{{c, c, 4 * kR}}, {{c, c, 4 * kR + gap}}}, kR));
  const app::ContactNetwork net = app::contact_network(sys, 1e-3);
  ASSERT_EQ(net.contacts, 1u);
  app::write_contacts(dir_ / "contacts.vtp", sys, net.contacts, {sys.time(), {}});
  const std::vector<double> f_n = io::VtpReader(read(dir_ / "contacts.vtp")).decode<double>("F_n");
  ASSERT_EQ(f_n.size(), 1u);
  EXPECT_GT(f_n[0], 0) << "repulsive";
  const double volume = 4.0 / 3.0 * units::pi * kR * kR * kR, arm = kR - 0.5e-7;
  for (std::size_t k = 0; k < 2; ++k) {
    EXPECT_NEAR(net.stress[9 * k + 8], f_n[0] * arm / volume, 1e-12 * f_n[0] * arm / volume);
    for (int a = 0; a < 8; ++a) EXPECT_NEAR(net.stress[9 * k + a], 0.0, 1e-9 * net.stress[9 * k + 8]) << a;
  }
}

TEST_F(ContactNetworkTest, PlanesArePolygons) {
  const System sys = lattice(1);
  const app::ContactNetwork net = app::contact_network(sys, 1e-3);
  io::write_vtp(dir_ / "walls.vtp", net.walls, {sys.time(), {{"wall_names", {"bottom"}}}});
  const io::VtpReader r(read(dir_ / "walls.vtp"));
  EXPECT_EQ(r.decode<std::int64_t>("wall"), std::vector<std::int64_t>{kBottom}) << "periodic: the floor only";
  EXPECT_EQ(r.decode<std::int64_t>("offsets"), std::vector<std::int64_t>{4});
  const auto points = r.decode<double>("Points");
  ASSERT_EQ(points.size(), 12u);
  for (int k = 0; k < 4; ++k) EXPECT_EQ(points[3 * k + 2], 0.0) << "the floor is z = 0";
  EXPECT_EQ(r.decode<double>("force"), (std::vector<double>{0, 0, 0})) << "nothing touches it";
}

}  // namespace
}  // namespace sedem
