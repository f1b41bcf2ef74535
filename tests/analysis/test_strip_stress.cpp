// Strip (local) stress, flow and power (SPEC.md section 5): the strip grid, Irving–Kirkwood
// segment splitting, strips adding up to the global tensors on a sheared dense scene, the
// two local shear-rate estimators on an imposed linear profile, and the CSV writer.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <dstmd/engine/hook_composition.hpp>
#include <dstmd/core/input_error.hpp>
#include <dstmd/analysis/observables.hpp>
#include <dstmd/core/shift_table.hpp>
#include <dstmd/engine/simulation.hpp>
#include <dstmd/analysis/strip_stress.hpp>
#include "support/test_support.hpp"

namespace dstmd {
namespace {

double sum_of_fractions(const std::vector<StripShare>& shares) {
  double sum = 0;
  for (const StripShare& s : shares) sum += s.fraction;
  return sum;
}

// --- strip grid -------------------------------------------------------------------------

TEST(StripGrid, UsesRoundedStripCountAndReportsActualWidth) {
  // Ly = 23 (the 24 x 20 scene at spacing 1.15): none of these targets divides it evenly.
  const double lx = 27.6, ly = 23.0;
  const StripGrid two_r(lx, ly, 1.4);  // 23 / 1.4 = 16.43
  EXPECT_EQ(two_r.count(), 16);
  EXPECT_DOUBLE_EQ(two_r.width(), 23.0 / 16);
  EXPECT_DOUBLE_EQ(two_r.area(), lx * 23.0 / 16);
  const StripGrid four_r(lx, ly, 5.6);  // 4.11
  EXPECT_EQ(four_r.count(), 4);
  EXPECT_DOUBLE_EQ(four_r.width(), 5.75);
  const StripGrid rounds_up(lx, ly, 2.1);  // 10.95
  EXPECT_EQ(rounds_up.count(), 11);
  EXPECT_DOUBLE_EQ(rounds_up.width(), 23.0 / 11);
  const StripGrid wider_than_box(lx, ly, 100.0);
  EXPECT_EQ(wider_than_box.count(), 1);
  EXPECT_DOUBLE_EQ(wider_than_box.width(), ly);
  EXPECT_THROW(StripGrid(lx, ly, 0.0), std::invalid_argument);
  EXPECT_THROW(StripGrid(lx, ly, -1.4), std::invalid_argument);
  EXPECT_THROW(StripGrid(lx, ly, std::nan("")), std::invalid_argument);
}

TEST(StripGrid, StripOfUsesTheSameBoundariesAsTheSplitting) {
  const StripGrid g(10.0, 23.0, 1.4);
  for (int k = 0; k < g.count(); ++k) {
    EXPECT_EQ(g.strip_of(k * g.width()), k) << k;  // a boundary belongs to the strip above
    EXPECT_EQ(g.strip_of(std::nextafter(k * g.width(), -1.0)), std::max(0, k - 1)) << k;
  }
  EXPECT_EQ(g.strip_of(std::nextafter(23.0, 0.0)), g.count() - 1);
}

TEST(PrimaryCellImage, MapsAcrossTheYBoundaryWithTheLeesEdwardsVelocityJump) {
  const double ly = 23.0, vb = 0.023;
  const PrimaryCellImage below = primary_cell_image(-0.3, 0.01, ly, vb);
  EXPECT_DOUBLE_EQ(below.y, ly - 0.3);
  EXPECT_DOUBLE_EQ(below.vx, 0.01 + vb);
  const PrimaryCellImage above = primary_cell_image(ly + 0.2, 0.01, ly, vb);
  EXPECT_NEAR(above.y, 0.2, 1e-14);  // 23.2 - 23 rounds
  EXPECT_DOUBLE_EQ(above.vx, 0.01 - vb);
  const PrimaryCellImage inside = primary_cell_image(5.0, 0.01, ly, vb);
  EXPECT_EQ(inside.y, 5.0);
  EXPECT_EQ(inside.vx, 0.01);
  // -tiny + Ly rounds to Ly: the point is y = 0 of its own cell (as the list's wrapping).
  const PrimaryCellImage tiny = primary_cell_image(-1e-17, 0.01, ly, vb);
  EXPECT_EQ(tiny.y, 0.0);
  EXPECT_DOUBLE_EQ(tiny.vx, 0.01);  // (vx + vb) - vb, as the list's wrapping
}

// --- Irving–Kirkwood segment splitting -------------------------------------------------

TEST(SegmentSplitting, SegmentInsideOneStripGoesWholeToIt) {
  const StripGrid g(10.0, 23.0, 1.4);              // w = 1.4375: strip 2 is [2.875, 4.3125)
  const auto inside = g.segment_shares(4.0, 0.9);  // 3.1 .. 4.0
  ASSERT_EQ(inside.size(), 1u);
  EXPECT_EQ(inside[0].strip, 2);
  EXPECT_EQ(inside[0].fraction, 1.0);
  const auto downward = g.segment_shares(3.1, -0.9);  // same segment seen from the other end
  ASSERT_EQ(downward.size(), 1u);
  EXPECT_EQ(downward[0].strip, 2);
  EXPECT_EQ(downward[0].fraction, 1.0);
}

TEST(SegmentSplitting, SegmentAcrossInteriorBoundariesSplitsByLength) {
  const StripGrid g(10.0, 10.0, 0.5);  // w = 0.5 exactly
  // 0.8 .. 2.2: 0.2 in strip 1, 0.5 in strips 2 and 3, 0.2 in strip 4.
  const auto shares = g.segment_shares(2.2, 1.4);
  ASSERT_EQ(shares.size(), 4u);
  const double expected[] = {0.2 / 1.4, 0.5 / 1.4, 0.5 / 1.4, 0.2 / 1.4};
  for (int m = 0; m < 4; ++m) {
    EXPECT_EQ(shares[m].strip, m + 1);
    EXPECT_NEAR(shares[m].fraction, expected[m], 1e-15);
  }
  EXPECT_NEAR(sum_of_fractions(shares), 1.0, 1e-15);
}

TEST(SegmentSplitting, SegmentCrossingTheYBoundaryGivesSharesToBothEnds) {
  const double ly = 23.0;
  const StripGrid g(10.0, ly, 1.4);
  const int top = g.count() - 1;
  // i just above y = 0, j's image below it (-0.3): 0.2 in strip 0, 0.3 in the top strip.
  {
    const auto s = g.segment_shares(0.2, 0.5);
    ASSERT_EQ(s.size(), 2u);
    EXPECT_EQ(s[0].strip, top);
    EXPECT_NEAR(s[0].fraction, 0.6, 1e-14);
    EXPECT_EQ(s[1].strip, 0);
    EXPECT_NEAR(s[1].fraction, 0.4, 1e-14);
    EXPECT_NEAR(sum_of_fractions(s), 1.0, 1e-15);
  }
  // i just below y = Ly, j's image above it (Ly + 0.3).
  {
    const auto s = g.segment_shares(ly - 0.1, -0.4);
    ASSERT_EQ(s.size(), 2u);
    EXPECT_EQ(s[0].strip, top);
    EXPECT_NEAR(s[0].fraction, 0.25, 1e-13);
    EXPECT_EQ(s[1].strip, 0);
    EXPECT_NEAR(s[1].fraction, 0.75, 1e-13);
  }
  // i itself outside [0, Ly) (not yet wrapped): mapped periodically, same shares.
  for (const double shift : {ly, -ly, 2 * ly}) {
    const auto a = g.segment_shares(0.2, 0.5);
    const auto b = g.segment_shares(0.2 + shift, 0.5);
    ASSERT_EQ(a.size(), b.size());
    for (std::size_t m = 0; m < a.size(); ++m) {
      EXPECT_EQ(a[m].strip, b[m].strip);
      EXPECT_NEAR(a[m].fraction, b[m].fraction, 1e-13);
    }
  }
  // i at -0.1 (unwrapped), j's image at 0.2: the segment crosses y = 0 from below.
  {
    const auto s = g.segment_shares(-0.1, -0.3);
    ASSERT_EQ(s.size(), 2u);
    EXPECT_EQ(s[0].strip, top);
    EXPECT_NEAR(s[0].fraction, 1.0 / 3.0, 1e-13);
    EXPECT_EQ(s[1].strip, 0);
    EXPECT_NEAR(s[1].fraction, 2.0 / 3.0, 1e-13);
  }
}

TEST(SegmentSplitting, SegmentOnAStripBoundaryGoesWholeToTheStripAbove) {
  const StripGrid g(10.0, 23.0, 1.4);
  const double w = g.width();
  for (int k = 0; k < g.count(); ++k) {
    // Horizontal segment (dy = 0) lying exactly on the boundary y = k w.
    const auto s = g.segment_shares(k * w, 0.0);
    ASSERT_EQ(s.size(), 1u) << k;
    EXPECT_EQ(s[0].strip, k);
    EXPECT_EQ(s[0].fraction, 1.0);
  }
  // y = Ly is y = 0 of the next cell.
  const auto at_top = g.segment_shares(23.0, 0.0);
  ASSERT_EQ(at_top.size(), 1u);
  EXPECT_EQ(at_top[0].strip, 0);
  // A segment ending exactly on a boundary gives no zero share to the next strip.
  const auto ends_on_boundary = g.segment_shares(3 * w, 0.5);
  ASSERT_EQ(ends_on_boundary.size(), 1u);
  EXPECT_EQ(ends_on_boundary[0].strip, 2);
  EXPECT_EQ(ends_on_boundary[0].fraction, 1.0);
  const auto starts_on_boundary = g.segment_shares(3 * w + 0.5, 0.5);
  ASSERT_EQ(starts_on_boundary.size(), 1u);
  EXPECT_EQ(starts_on_boundary[0].strip, 3);
}

TEST(SegmentSplitting, FractionsOfManySegmentsArePositiveAndSumToOne) {
  const auto scene = test::random_scene(2000, 30.0, 23.0, 99);
  for (const double target : {0.5, 1.4, 5.6, 100.0}) {
    const StripGrid g(30.0, 23.0, target);
    for (std::size_t a = 0; a < scene.particles.size(); ++a) {
      // Heights anywhere within a skin of the cell, segments up to 1.4 long either way.
      const double yi = scene.particles.y[a] * 1.1 - 1.15;
      const double dy = (scene.particles.x[a] / 30.0 - 0.5) * 2.8;
      const auto shares = g.segment_shares(yi, dy);
      ASSERT_FALSE(shares.empty());
      for (const StripShare& s : shares) {
        EXPECT_GT(s.fraction, 0.0);
        EXPECT_GE(s.strip, 0);
        EXPECT_LT(s.strip, g.count());
      }
      EXPECT_NEAR(sum_of_fractions(shares), 1.0, 4e-15) << yi << " " << dy;
    }
  }
}

// --- strips add up to the global tensors on a sheared dense scene ------------------------

struct ContactRecorder {
  static constexpr bool enabled = true;
  std::vector<ContactSample> contacts;
  void contact(const ContactSample& s) { contacts.push_back(s); }
  void separation(const SeparationSample&) {}
};

EngineSettings shear_settings() {
  EngineSettings s;
  s.law = ContactLaw{1.0, 0.5, 1.0, 1.0, 0.5, true, true};
  return s;
}

// The relaxed 24 x 20 scene (Lx = 27.6, Ly = 23) sheared at rate 1e-3 for 300 steps.
Simulation& sheared_scene() {
  static Simulation* sim = [] {
    const auto scene = test::relaxed_scene(24, 20, 1.15, 1e-3, 1e-3, 21);
    auto* s = new Simulation(scene.particles, LeesEdwardsBox(scene.lx, scene.ly, 1e-3, 0.05),
                             shear_settings());
    s->run(300);
    return s;
  }();
  return *sim;
}

int particles_outside_primary_cell(const Simulation& sim) {
  int outside = 0;
  for (std::size_t a = 0; a < sim.particles().size(); ++a)
    outside += sim.particles().y[a] < 0.0 || sim.particles().y[a] >= sim.box().ly();
  return outside;
}

TEST(StripStress, StripsAddUpToTheGlobalContactStressForSeveralWidths) {
  Simulation& sim = sheared_scene();
  const std::size_t n = sim.particles().size();
  GlobalObservablesHook global(n);
  StripStressHook two_r(sim.box(), 1.4), four_r(sim.box(), 5.6), uneven(sim.box(), 2.1);
  ContactRecorder recorder;
  CompositeHook hooks(global, two_r, four_r, uneven, recorder);
  // Sample a step after which some particle sits outside [0, Ly) (it crossed since the
  // last list build), so that the periodic mapping of heights matters. Such stretches
  // last a few to tens of steps in this scene.
  bool outside = false;
  for (int attempt = 0; attempt < 20 && !outside; ++attempt) {
    for (int k = 0; k < 3000 && particles_outside_primary_cell(sim) == 0; ++k) sim.step();
    global = GlobalObservablesHook(n);
    for (StripStressHook* h : {&two_r, &four_r, &uneven}) h->clear();
    recorder.contacts.clear();
    sim.step(hooks);
    outside = particles_outside_primary_cell(sim) > 0;
  }
  ASSERT_TRUE(outside) << "no particle outside [0, Ly) at a sampled step";
  const GlobalObservables g = global.finish(sim);
  const double area = sim.box().area();

  // The scene really exercises the Lees–Edwards boundary.
  std::int64_t image_contacts = 0;
  double scale = 0;  // sum_c |r| |f| / A: the size of a round-off error in a stress
  for (const ContactSample& c : recorder.contacts) {
    image_contacts += shift_ky(c.shift) != 0;
    scale += c.r * std::hypot(c.fnx + c.ftx, c.fny + c.fty);
  }
  scale /= area;
  ASSERT_GT(recorder.contacts.size(), 400u);
  ASSERT_GT(image_contacts, 5);
  ASSERT_GT(sim.box().offset(sim.step_count()), 0.0);
  // Every contact's fractions sum to 1 (SPEC.md section 5), for each grid.
  for (const StripStressHook* hook : {&two_r, &four_r, &uneven})
    for (const ContactSample& c : recorder.contacts)
      ASSERT_NEAR(sum_of_fractions(hook->grid().segment_shares(sim.particles().y[c.i], c.dy)), 1.0,
                  4e-15);

  for (StripStressHook* hook : {&two_r, &four_r, &uneven}) {
    const StripProfile p = hook->finish(sim);
    SCOPED_TRACE("strips " + std::to_string(p.strips));
    EXPECT_EQ(p.strips, hook->strips());
    EXPECT_DOUBLE_EQ(p.width, sim.box().ly() / p.strips);
    EXPECT_DOUBLE_EQ(p.strip_area, sim.box().lx() * p.width);
    EXPECT_EQ(p.contacts, g.contacts);
    EXPECT_GT(p.boundary_crossing_contacts, 0);
    Tensor2 sn, st;
    double weight = 0;
    for (int k = 0; k < p.strips; ++k) {
      const double ak = p.strip_area;
      sn.xx += ak * p.stress_normal[k].xx;
      sn.xy += ak * p.stress_normal[k].xy;
      sn.yx += ak * p.stress_normal[k].yx;
      sn.yy += ak * p.stress_normal[k].yy;
      st.xx += ak * p.stress_tangential[k].xx;
      st.xy += ak * p.stress_tangential[k].xy;
      st.yx += ak * p.stress_tangential[k].yx;
      st.yy += ak * p.stress_tangential[k].yy;
      weight += p.contact_weight[k];
      EXPECT_DOUBLE_EQ(p.couple_stress[k], p.stress_tangential[k].xy - p.stress_tangential[k].yx);
    }
    // sum_k A_k sigma^k = A sigma (SPEC.md section 5): round-off only.
    const double tol = 1e-13 * scale * area;
    EXPECT_NEAR(sn.xx, area * g.stress_normal.xx, tol);
    EXPECT_NEAR(sn.xy, area * g.stress_normal.xy, tol);
    EXPECT_NEAR(sn.yx, area * g.stress_normal.yx, tol);
    EXPECT_NEAR(sn.yy, area * g.stress_normal.yy, tol);
    EXPECT_NEAR(st.xx, area * g.stress_tangential.xx, tol);
    EXPECT_NEAR(st.xy, area * g.stress_tangential.xy, tol);
    EXPECT_NEAR(st.yx, area * g.stress_tangential.yx, tol);
    EXPECT_NEAR(st.yy, area * g.stress_tangential.yy, tol);
    // The test is not trivial: a tangential shear stress and a couple stress exist.
    EXPECT_GT(std::fabs(g.stress_tangential.xy - g.stress_tangential.yx), 1e-8 * scale);
    EXPECT_NEAR(weight, static_cast<double>(g.contacts), 1e-11 * g.contacts);

    // Independently: sample each segment at M points, map each point into [0, Ly) and
    // bin it. Each contact's shares are then right to 1/M per boundary it crosses.
    const int m_points = 10000;
    const double w = p.width, ly = sim.box().ly();
    std::vector<double> sampled_xy_n(p.strips, 0.0), sampled_yx_t(p.strips, 0.0);
    double bound = 0;
    for (const ContactSample& c : recorder.contacts) {
      const double yi = sim.particles().y[c.i];
      for (int m = 0; m < m_points; ++m) {
        double y = std::fmod(yi - (m + 0.5) / m_points * c.dy, ly);
        if (y < 0) y += ly;
        const int k = std::min(p.strips - 1, static_cast<int>(y / w));
        sampled_xy_n[k] -= c.dx * c.fny / m_points / p.strip_area;
        sampled_yx_t[k] -= c.dy * c.ftx / m_points / p.strip_area;
      }
      bound += 2.0 / m_points * (std::fabs(c.dx * c.fny) + std::fabs(c.dy * c.ftx));
    }
    bound /= p.strip_area;
    for (int k = 0; k < p.strips; ++k) {
      EXPECT_NEAR(p.stress_normal[k].xy, sampled_xy_n[k], bound) << k;
      EXPECT_NEAR(p.stress_tangential[k].yx, sampled_yx_t[k], bound) << k;
    }
  }
  EXPECT_EQ(two_r.strips(), 16);
  EXPECT_DOUBLE_EQ(two_r.width(), 23.0 / 16);
  EXPECT_EQ(four_r.strips(), 4);
  EXPECT_DOUBLE_EQ(four_r.width(), 5.75);
  EXPECT_EQ(uneven.strips(), 11);
}

TEST(StripStress, KineticStripMassesSumToTotalMassAndKineticStressToTheGlobalOne) {
  Simulation& sim = sheared_scene();
  const std::size_t n = sim.particles().size();
  GlobalObservablesHook global(n);
  StripStressHook two_r(sim.box(), 1.4), four_r(sim.box(), 5.6);
  CompositeHook hooks(global, two_r, four_r);
  sim.step(hooks);
  const GlobalObservables g = global.finish(sim);
  const Particles& p = sim.particles();
  double total_mass = 0, ke = 0;
  for (std::size_t a = 0; a < n; ++a) {
    total_mass += p.mass[a];
    ke += p.mass[a] * (p.vx[a] * p.vx[a] + p.vy[a] * p.vy[a]);
  }
  for (StripStressHook* hook : {&two_r, &four_r}) {
    const StripProfile s = hook->finish(sim);
    double mass = 0;
    std::int64_t count = 0;
    Tensor2 kin;
    for (int k = 0; k < s.strips; ++k) {
      mass += s.mass[k];
      count += s.particles[k];
      EXPECT_GT(s.particles[k], 1);
      kin.xx += s.strip_area * s.stress_kinetic[k].xx;
      kin.xy += s.strip_area * s.stress_kinetic[k].xy;
      kin.yy += s.strip_area * s.stress_kinetic[k].yy;
      EXPECT_EQ(s.stress_kinetic[k].xy, s.stress_kinetic[k].yx);
    }
    EXPECT_EQ(count, static_cast<std::int64_t>(n));
    EXPECT_NEAR(mass, total_mass, 1e-13 * total_mass);
    if (s.strips == 16) {
      // The global kinetic stress is measured about the mean flow of 2 R_max strips, the
      // same 16 strips: the kinetic parts add up as well.
      const double area = sim.box().area();
      EXPECT_NEAR(kin.xx, area * g.stress_kinetic.xx, 1e-12 * ke);
      EXPECT_NEAR(kin.xy, area * g.stress_kinetic.xy, 1e-12 * ke);
      EXPECT_NEAR(kin.yy, area * g.stress_kinetic.yy, 1e-12 * ke);
    }
  }
}

TEST(StripStress, LocalPowerIsStripStressTimesLocalShearRate) {
  Simulation& sim = sheared_scene();
  StripStressHook hook(sim.box(), 1.4);
  sim.step(hook);
  const StripProfile s = hook.finish(sim);
  double mean_central = 0;
  for (int k = 0; k < s.strips; ++k) {
    EXPECT_EQ(s.power_normal_central[k], s.stress_normal[k].xy * s.shear_rate_central[k]);
    EXPECT_EQ(s.power_tangential_central[k], s.couple_stress[k] * s.shear_rate_central[k]);
    EXPECT_EQ(s.power_normal_least_squares[k],
              s.stress_normal[k].xy * s.shear_rate_least_squares[k]);
    EXPECT_EQ(s.power_tangential_least_squares[k],
              s.couple_stress[k] * s.shear_rate_least_squares[k]);
    EXPECT_TRUE(std::isfinite(s.shear_rate_least_squares[k]));
    mean_central += s.shear_rate_central[k];
  }
  // The central differences telescope: sum_k = 2 rate Ly / (2 w), so their mean over the
  // n strips is rate Ly / (n w) = the imposed rate, whatever the local profile.
  EXPECT_NEAR(mean_central / s.strips, sim.box().shear_rate(), 1e-12);
}

// Moving particle images across the y boundary by hand (as between list rebuilds) changes
// nothing: the flow uses the Lees–Edwards mapped position and velocity.
TEST(StripFlow, ParticlesOutsideThePrimaryCellAreMappedWithTheVelocityJump) {
  Simulation& sim = sheared_scene();
  const LeesEdwardsBox& box = sim.box();
  const StripGrid grid(box.lx(), box.ly(), 1.4);
  StripProfile inside, outside;
  measure_strip_flow(sim.particles(), box, grid, inside);
  Particles moved = sim.particles();
  int moved_count = 0;
  for (std::size_t a = 0; a < moved.size(); ++a) {
    if (a % 3 != 0) continue;
    const double up = moved.y[a] < 0.5 * box.ly() ? 1.0 : -1.0;  // to the far image
    moved.y[a] -= up * box.ly();                                 // below 0 or above Ly
    moved.vx[a] -= up * box.boundary_velocity();
    ++moved_count;
  }
  ASSERT_GT(moved_count, 100);
  measure_strip_flow(moved, box, grid, outside);
  for (int k = 0; k < grid.count(); ++k) {
    EXPECT_EQ(inside.particles[k], outside.particles[k]) << k;
    EXPECT_NEAR(inside.mass[k], outside.mass[k], 1e-13 * inside.mass[k]);
    EXPECT_NEAR(inside.mean_vx[k], outside.mean_vx[k], 1e-13);
    EXPECT_NEAR(inside.mean_vy[k], outside.mean_vy[k], 1e-13);
    EXPECT_NEAR(inside.shear_rate_least_squares[k], outside.shear_rate_least_squares[k], 1e-11);
  }
}

// --- local shear rate estimators -------------------------------------------------------

// Two equal disks per strip at y_c +- w/4, no contacts, vx = g y + c: each strip's mean
// height is its centre, so both estimators must give g.
Particles linear_profile(const StripGrid& grid, double g, double c) {
  const int n = grid.count();
  Particles p = test::make_particles(static_cast<std::size_t>(2 * n), 0.2);
  for (int k = 0; k < n; ++k) {
    for (int m = 0; m < 2; ++m) {
      const std::size_t a = static_cast<std::size_t>(2 * k + m);
      p.x[a] = 0.5 + 1.0 * m + 2.5 * (k % 4);
      p.y[a] = grid.y_centre(k) + (m == 0 ? -0.25 : 0.25) * grid.width();
      p.vx[a] = g * p.y[a] + c;
      p.vy[a] = 0.0;
    }
  }
  return p;
}

TEST(LocalShearRate, BothEstimatorsRecoverAnImposedLinearProfile) {
  const double g = 2.5e-3, c = -0.3;
  for (const double target : {1.4, 2.8, 5.6}) {
    const LeesEdwardsBox box(12.0, 23.0, g, 0.05);
    const StripGrid grid(box.lx(), box.ly(), target);
    StripProfile s;
    measure_strip_flow(linear_profile(grid, g, c), box, grid, s);
    for (int k = 0; k < grid.count(); ++k) {
      EXPECT_NEAR(s.shear_rate_least_squares[k], g, 1e-12 * g) << k;
      EXPECT_NEAR(s.shear_rate_central[k], g, 1e-12 * g) << k;  // including both ends
      EXPECT_NEAR(s.mean_vx[k], g * grid.y_centre(k) + c, 1e-14);
      const double du = g * 0.25 * grid.width();
      // Kinetic stress about U_k: both disks have u_x = +-g w/4, u_y = 0.
      const double kinetic_xx = -s.mass[k] * du * du / grid.area();
      EXPECT_NEAR(s.stress_kinetic[k].xx, kinetic_xx, 1e-12 * std::fabs(kinetic_xx));
      EXPECT_EQ(s.stress_kinetic[k].xy, 0.0);
      EXPECT_EQ(s.stress_kinetic[k].yy, 0.0);
    }
  }
}

TEST(LocalShearRate, HookOnAContactFreeSimulationRecoversTheImposedProfile) {
  const double g = 1e-3, c = 0.02;
  const LeesEdwardsBox box(12.0, 23.0, g, 0.05);
  const StripGrid grid(box.lx(), box.ly(), 1.4);
  Simulation sim(linear_profile(grid, g, c), box, shear_settings());
  sim.run(5);
  StripStressHook hook(sim.box(), 1.4);
  sim.step(hook);
  const StripProfile s = hook.finish(sim);
  EXPECT_EQ(s.contacts, 0);
  for (int k = 0; k < s.strips; ++k) {
    EXPECT_NEAR(s.shear_rate_least_squares[k], g, 1e-11 * g);
    EXPECT_NEAR(s.shear_rate_central[k], g, 1e-11 * g);
    EXPECT_EQ(s.stress_normal[k].xy, 0.0);
    EXPECT_EQ(s.power_normal_central[k], 0.0);
    EXPECT_EQ(s.particles[k], 2);
  }
}

TEST(LocalShearRate, EmptyStripsAndSingleHeightsGiveNaNNotGarbage) {
  const LeesEdwardsBox box(12.0, 23.0, 1e-3, 0.05);
  const StripGrid grid(box.lx(), box.ly(), 1.4);
  Particles p = test::make_particles(1, 0.5);
  p.x[0] = 1.0;
  p.y[0] = grid.y_centre(3);
  StripProfile s;
  measure_strip_flow(p, box, grid, s);
  EXPECT_TRUE(std::isnan(s.shear_rate_least_squares[3]));  // one particle: no slope
  EXPECT_TRUE(std::isnan(s.mean_vx[0]));
  EXPECT_TRUE(std::isnan(s.shear_rate_central[1]));
  EXPECT_EQ(s.mass[3], p.mass[0]);
}

// --- CSV --------------------------------------------------------------------------------

TEST(StripProfileWriter, WritesOneRowPerStripAndRefusesToOverwrite) {
  Simulation& sim = sheared_scene();
  StripStressHook hook(sim.box(), 5.6);
  sim.step(hook);
  const StripProfile s = hook.finish(sim);
  const std::string dir = test::make_temp_dir("strips");
  const std::string path = dir + "/strips.csv";
  {
    StripProfileWriter w(path, false);
    w.write(s);
    w.write(s);
  }
  EXPECT_THROW(StripProfileWriter(path, false), InputError);
  {
    StripProfileWriter w(path, false, true);  // append: no second header
    w.write(s);
  }
  std::ifstream in(path);
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line.rfind("step,time,strain,boundary_displacement,strip,", 0), 0u);
  std::size_t header_commas = 0;
  for (char ch : line) header_commas += ch == ',';
  EXPECT_EQ(header_commas + 1, StripProfileWriter::columns().size());
  int rows = 0;
  while (std::getline(in, line)) {
    std::size_t commas = 0;
    for (char ch : line) commas += ch == ',';
    EXPECT_EQ(commas, header_commas);
    EXPECT_EQ(std::stoll(line), s.step);
    ++rows;
  }
  EXPECT_EQ(rows, 3 * s.strips);
  {
    StripProfileWriter w(path, true);  // told to overwrite
    w.write(s);
  }
  std::ifstream again(path);
  rows = -1;
  while (std::getline(again, line)) ++rows;
  EXPECT_EQ(rows, s.strips);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace dstmd
