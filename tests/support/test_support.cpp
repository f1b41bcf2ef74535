#include "support/test_support.hpp"

#include <algorithm>

#include <atomic>
#include <cmath>
#include <cstring>
#include <fstream>
#include <sstream>
#include <tuple>

#include <gtest/gtest.h>
#include <filesystem>
#include <unistd.h>

namespace dstmd::test {

Simulation sheared_dense_scene(double near_skin, std::int64_t min_lifetime, double rate,
                               double v) {
  static const Scene relaxed = relaxed_scene(40, 40, 1.15, 0.0, 0.0, 5, 1500);
  Scene scene = relaxed;
  for (std::size_t a = 0; a < scene.particles.size(); ++a) {
    scene.particles.vx[a] = v * std::sin(1.3 * a) + rate * scene.particles.y[a];
    scene.particles.vy[a] = v * std::cos(0.7 * a);
    scene.particles.omega[a] = v * std::sin(2.1 * a);
  }
  EngineSettings s;
  s.law = ContactLaw{1.0, 0.5, 1.0, 1.0, 0.5, true, true};
  s.neighbours.skin = 0.2;
  s.neighbours.near_skin = near_skin;
  s.neighbours.near_min_lifetime = min_lifetime;
  s.neighbours.sort_every = 3;
  return Simulation(scene.particles, LeesEdwardsBox(scene.lx, scene.ly, rate, 0.05), s);
}

std::string read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

bool same_bits(const aligned_vector<double>& a, const aligned_vector<double>& b, std::size_t n) {
  return a.size() >= n && b.size() >= n && std::memcmp(a.data(), b.data(), n * sizeof(double)) == 0;
}

void expect_same_dynamics(const Particles& p, const Particles& q) {
  ASSERT_EQ(p.size(), q.size());
  const std::size_t n = p.size();
  for (const auto& [name, u, w] : {std::tuple{"x", &p.x, &q.x},
                                   {"y", &p.y, &q.y},
                                   {"vx", &p.vx, &q.vx},
                                   {"vy", &p.vy, &q.vy},
                                   {"omega", &p.omega, &q.omega},
                                   {"fx", &p.fx, &q.fx},
                                   {"fy", &p.fy, &q.fy},
                                   {"torque", &p.torque, &q.torque}})
    EXPECT_TRUE(same_bits(*u, *w, n)) << name;
}

void expect_same_list(const VerletList& l, const VerletList& m) {
  ASSERT_EQ(l.size(), m.size());
  const std::size_t np = l.size();
  EXPECT_EQ(std::memcmp(l.i.data(), m.i.data(), np * sizeof(std::int32_t)), 0);
  EXPECT_EQ(std::memcmp(l.j.data(), m.j.data(), np * sizeof(std::int32_t)), 0);
  EXPECT_EQ(std::memcmp(l.shift.data(), m.shift.data(), np), 0);
  for (const auto& [name, u, w] : {std::tuple{"history_x", &l.history_x, &m.history_x},
                                   {"history_y", &l.history_y, &m.history_y},
                                   {"force_x", &l.force_x, &m.force_x},
                                   {"force_y", &l.force_y, &m.force_y},
                                   {"torque_unit", &l.torque_unit, &m.torque_unit}})
    EXPECT_TRUE(same_bits(*u, *w, np)) << name;
}

std::string source_dir() { return DSTMD_SOURCE_DIR; }

std::string shared_reference_dir() {
  return (std::filesystem::path(DSTMD_SOURCE_DIR) / ".." / "shared" / "reference").string();
}

std::string make_temp_dir(const std::string& tag) {
  static std::atomic<int> counter{0};
  auto dir = std::filesystem::temp_directory_path() /
             ("dstmd-" + tag + "-" + std::to_string(::getpid()) + "-" +
              std::to_string(counter++));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir.string();
}

Particles make_particles(std::size_t n, double r) {
  Particles p;
  p.resize(n);
  for (std::size_t a = 0; a < n; ++a) {
    p.id[a] = static_cast<std::int64_t>(a + 1);
    p.type[a] = 1;
    p.radius[a] = r;
    p.mass[a] = M_PI * r * r;
  }
  return p;
}


Scene lattice_scene(int nx, int ny, double spacing, double jitter, double v, double w,
                    std::uint64_t seed) {
  SplitMix rng{seed};
  Scene s;
  s.lx = nx * spacing;
  s.ly = ny * spacing;
  const std::size_t n = static_cast<std::size_t>(nx) * static_cast<std::size_t>(ny);
  s.particles.resize(n);
  Particles& p = s.particles;
  for (std::size_t a = 0; a < n; ++a) {
    const int ix = static_cast<int>(a % static_cast<std::size_t>(nx));
    const int iy = static_cast<int>(a / static_cast<std::size_t>(nx));
    const bool large = rng.uniform() < 0.5;
    p.id[a] = static_cast<std::int64_t>(a + 1);
    p.type[a] = large ? 2 : 1;
    p.radius[a] = large ? 0.7 : 0.5;
    p.mass[a] = M_PI * p.radius[a] * p.radius[a];
    p.x[a] = (ix + 0.5) * spacing + jitter * rng.symmetric();
    p.y[a] = (iy + 0.5) * spacing + jitter * rng.symmetric();
    p.vx[a] = v * rng.symmetric();
    p.vy[a] = v * rng.symmetric();
    p.omega[a] = w * rng.symmetric();
  }
  return s;
}

Scene relaxed_scene(int nx, int ny, double spacing, double v, double w, std::uint64_t seed,
                    int steps) {
  Scene s = lattice_scene(nx, ny, spacing, 0.05, 0.0, 0.0, seed);
  EngineSettings settings;
  settings.law = ContactLaw{1.0, 0.5, 1.0, 1.0, 0.5, true, true};
  settings.viscous_damping = 0.5;
  Simulation sim(s.particles, LeesEdwardsBox(s.lx, s.ly, 0.0, 0.05), settings);
  sim.run(steps);
  s.particles = sim.particles();
  SplitMix rng{seed ^ 0xABCDEFull};
  Particles& p = s.particles;
  for (std::size_t a = 0; a < p.size(); ++a) {
    p.vx[a] = v * rng.symmetric();
    p.vy[a] = v * rng.symmetric();
    p.omega[a] = w * rng.symmetric();
    p.fx[a] = p.fy[a] = p.torque[a] = 0.0;
  }
  return s;
}

Scene random_scene(std::size_t n, double lx, double ly, std::uint64_t seed) {
  SplitMix rng{seed};
  Scene s;
  s.lx = lx;
  s.ly = ly;
  s.particles.resize(n);
  Particles& p = s.particles;
  for (std::size_t a = 0; a < n; ++a) {
    const bool large = rng.uniform() < 0.5;
    p.id[a] = static_cast<std::int64_t>(a + 1);
    p.type[a] = large ? 2 : 1;
    p.radius[a] = large ? 0.7 : 0.5;
    p.mass[a] = M_PI * p.radius[a] * p.radius[a];
    p.x[a] = lx * rng.uniform();
    p.y[a] = ly * rng.uniform();
  }
  return s;
}

void reverse_pair_order(VerletList& list) {
  const std::size_t np = list.size();
  auto reverse = [&](auto& a) { std::reverse(a.begin(), a.begin() + np); };
  reverse(list.i);
  reverse(list.j);
  reverse(list.shift);
  for (auto* a : {&list.history_x, &list.history_y, &list.force_x, &list.force_y,
                  &list.torque_unit, &list.effective_mass, &list.radius_i, &list.radius_j})
    reverse(*a);
  for (std::uint32_t& e : list.incident)
    e = static_cast<std::uint32_t>(((np - 1 - (e >> 1)) << 1) | (e & 1u));
}

}  // namespace dstmd::test
