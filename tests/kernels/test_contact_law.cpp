// Contact law against analytic solutions (SPEC.md section 1).
#include <gtest/gtest.h>

#include <cmath>

#include <dstmd/kernels/contact/contact_kernel_scalar.hpp>
#include <dstmd/engine/simulation.hpp>
#include "support/test_support.hpp"

namespace dstmd {
namespace {

struct Collision {
  double contact_time;
  double restitution;
};

// Two disks on the x axis approaching head-on with relative speed v0 in a large box,
// no rotation possible (head-on: zero tangential velocity). The contact time is measured
// from the linear interpolation of the overlap crossing zero.
Collision collide(double ri, double rj, bool mass_weighted, double dt) {
  Particles p;
  p.resize(2);
  const double v0 = 0.01;
  const double gap = 0.001;
  p.id[0] = 1, p.id[1] = 2;
  p.radius[0] = ri, p.radius[1] = rj;
  p.mass[0] = M_PI * ri * ri, p.mass[1] = M_PI * rj * rj;
  p.x[0] = 10.0, p.y[0] = 10.0;
  p.x[1] = 10.0 + ri + rj + gap, p.y[1] = 10.0;
  // Centre-of-mass frame: total momentum zero.
  const double mt = p.mass[0] + p.mass[1];
  p.vx[0] = v0 * p.mass[1] / mt;
  p.vx[1] = -v0 * p.mass[0] / mt;
  EngineSettings s;
  s.law = ContactLaw{1.0, 0.5, 1.0, 1.0, 1.0, true, mass_weighted};
  Simulation sim(p, LeesEdwardsBox(20.0, 20.0, 0.0, dt), s);
  auto overlap = [&] {
    const auto& q = sim.particles();
    return ri + rj - std::fabs(q.x[1] - q.x[0]);
  };
  double t_start = -1, t_end = -1, prev = overlap();
  for (int k = 1; k < 10'000'000 && t_end < 0; ++k) {
    sim.step();
    const double now = overlap();
    const double t = k * dt;
    if (prev <= 0 && now > 0) t_start = t - dt * now / (now - prev);
    if (prev > 0 && now <= 0) t_end = t - dt * now / (now - prev);
    prev = now;
  }
  const auto& q = sim.particles();
  return {t_end - t_start, (q.vx[1] - q.vx[0]) / v0};
}

Collision analytic(double ri, double rj, bool mass_weighted) {
  const double mi = M_PI * ri * ri, mj = M_PI * rj * rj;
  const double meff = mi * mj / (mi + mj);
  const double c = mass_weighted ? meff * 1.0 : 1.0;  // damping coefficient
  const double z = c / (2.0 * meff);
  const double tc = M_PI / std::sqrt(1.0 / meff - z * z);
  return {tc, std::exp(-z * tc)};
}

TEST(HeadOnCollision, ContactTimeAndRestitutionMatchAnalyticBothDampingConventions) {
  const double radii[3][2] = {{0.5, 0.5}, {0.5, 0.7}, {0.7, 0.7}};
  for (bool weighted : {true, false}) {
    for (const auto& r : radii) {
      // The contact ends between two steps and the dashpot force of the last overlapping
      // evaluation acts for a whole step: an O((c / m_eff) dt) error in the exit velocity,
      // 2.5 dt for the raw convention. dt = 1e-4 keeps it at 2.5e-4 < 1e-3; the contact
      // time (interpolated crossings) is O(dt^2).
      const Collision got = collide(r[0], r[1], weighted, 1e-4);
      const Collision want = analytic(r[0], r[1], weighted);
      EXPECT_NEAR(got.contact_time / want.contact_time, 1.0, 1e-3)
          << "radii " << r[0] << "," << r[1] << " weighted " << weighted;
      EXPECT_NEAR(got.restitution / want.restitution, 1.0, 1e-3)
          << "radii " << r[0] << "," << r[1] << " weighted " << weighted;
    }
  }
}

TEST(HeadOnCollision, SpecValuesForThePaperParameters) {
  // SPEC.md section 1 quotes t_c and e for the paper's pairs.
  EXPECT_NEAR(analytic(0.5, 0.5, true).contact_time, 2.07, 0.005);
  EXPECT_NEAR(analytic(0.5, 0.7, true).contact_time, 2.43, 0.005);
  EXPECT_NEAR(analytic(0.7, 0.7, true).contact_time, 3.07, 0.005);
  // SPEC.md rounds e = 0.3547 to 0.36; the analytic value is exp(-t_c / 2) = 0.3547.
  EXPECT_NEAR(analytic(0.5, 0.5, true).restitution, 0.3547, 0.0001);
  EXPECT_NEAR(analytic(0.5, 0.7, true).restitution, 0.30, 0.005);
  EXPECT_NEAR(analytic(0.7, 0.7, true).restitution, 0.22, 0.005);
  EXPECT_NEAR(analytic(0.5, 0.5, false).contact_time, 3.27, 0.005);
  EXPECT_NEAR(analytic(0.7, 0.7, false).restitution, 0.113, 0.0005);
}

// ----- Tangential force: kernel level, one pair with prescribed kinematics -----

struct OnePair {
  double x[2] = {0.0, 0.0}, y[2] = {0.0, 0.0}, vx[2] = {0, 0}, vy[2] = {0, 0}, w[2] = {0, 0};
  double radius[2] = {0.5, 0.5}, mass[2] = {M_PI * 0.25, M_PI * 0.25};
  std::int32_t i = 0, j = 1;
  std::uint8_t shift = shift_index(0, 0);
  double hx = 0, hy = 0, fx = 0, fy = 0, tu = 0;
  ParticleView view() const { return {x, y, vx, vy, w, radius, mass}; }
  PairView pair() { return {&i, &j, &shift, &hx, &hy, &fx, &fy, &tu}; }
};

struct LastSample {
  static constexpr bool enabled = true;
  ContactSample s{};
  int calls = 0;
  void contact(const ContactSample& c) {
    s = c;
    ++calls;
  }
  void separation(const SeparationSample&) {}
};

TEST(TangentialForce, StickingContactIsALinearSpringPlusDashpot) {
  // Disk i sits above j with overlap 0.01; i slides in +x at speed v: v_t = (v, 0).
  OnePair p;
  p.y[0] = 0.99;
  const double v = 1e-4, dt = 0.05;
  p.vx[0] = v;
  const ContactLaw law{1.0, 0.5, 1.0, 1.0, 1.0, true, true};
  const ShiftTable shifts = ShiftTable::make(100, 100, 0, 0);
  const double meff = p.mass[0] / 2;
  for (int k = 1; k <= 20; ++k) {
    LastSample hook;
    contact_forces_scalar<true>(p.view(), p.pair(), 0, 1, shifts, law, dt, hook);
    ASSERT_FALSE(hook.s.sliding);
    // History grows linearly: xi = k v dt; force = -(kt xi + m_eff gamma_t v_t).
    EXPECT_NEAR(p.hx, k * v * dt, 1e-18);
    EXPECT_EQ(p.hy, 0.0);
    EXPECT_NEAR(hook.s.ftx, -(0.5 * k * v * dt + meff * v), 1e-17);
    // Torque on each disk: -R (n x F_t)_z with n = (0, 1): (n x F)_z = -F_x.
    EXPECT_NEAR(hook.s.torque_i, 0.5 * hook.s.ftx, 1e-18);
    EXPECT_NEAR(hook.s.torque_j, 0.5 * hook.s.ftx, 1e-18);
  }
}

TEST(TangentialForce, SlidingContactSitsOnTheCoulombCapAndResetsHistory) {
  OnePair p;
  p.y[0] = 0.99;
  p.vx[0] = 0.05;
  const double dt = 0.05;
  const ContactLaw law{1.0, 0.5, 1.0, 1.0, 0.3, true, true};
  const ShiftTable shifts = ShiftTable::make(100, 100, 0, 0);
  const double meff = p.mass[0] / 2;
  int sliding_steps = 0;
  for (int k = 1; k <= 50; ++k) {
    LastSample hook;
    contact_forces_scalar<true>(p.view(), p.pair(), 0, 1, shifts, law, dt, hook);
    const ContactSample& s = hook.s;
    const double fn = std::hypot(s.fnx, s.fny);
    const double ft = std::hypot(s.ftx, s.fty);
    EXPECT_LE(ft, law.mu * fn * (1 + 1e-15));
    if (s.sliding) {
      ++sliding_steps;
      EXPECT_NEAR(ft, law.mu * fn, 1e-15 * fn);
      // Reset formula: spring plus dashpot of the stored history gives the capped force.
      EXPECT_NEAR(-(law.kt * s.xi_x + meff * law.gamma_t * s.vtx), s.ftx, 1e-16);
      EXPECT_NEAR(-(law.kt * s.xi_y + meff * law.gamma_t * s.vty), s.fty, 1e-16);
      const double scale = law.mu * fn /
          std::hypot(law.kt * s.xi_trial_x + meff * law.gamma_t * s.vtx,
                     law.kt * s.xi_trial_y + meff * law.gamma_t * s.vty);
      const double c = meff * law.gamma_t * s.vtx / law.kt;
      EXPECT_NEAR(s.xi_x, scale * (s.xi_trial_x + c) - c, 1e-16);
    }
  }
  EXPECT_GT(sliding_steps, 40);
}

TEST(TangentialForce, HistoryIsZeroedOnSeparationAndProjectedOntoTheContactPlane) {
  OnePair p;
  p.y[0] = 0.99;
  p.vx[0] = 1e-3;
  p.vy[0] = 0.0;
  const ContactLaw law{1.0, 0.5, 1.0, 1.0, 1.0, true, true};
  const ShiftTable shifts = ShiftTable::make(100, 100, 0, 0);
  NoHook none;
  contact_forces_scalar<true>(p.view(), p.pair(), 0, 1, shifts, law, 0.05, none);
  ASSERT_GT(p.hx, 0.0);
  // Rotate the contact by moving i sideways: history must be perpendicular to the new n.
  p.x[0] = 0.3;
  p.y[0] = std::sqrt(0.99 * 0.99 - 0.09);
  contact_forces_scalar<true>(p.view(), p.pair(), 0, 1, shifts, law, 0.05, none);
  EXPECT_NEAR(p.hx * p.x[0] + p.hy * p.y[0], 0.0, 1e-18);
  // Separate: the history is zeroed at once and no force acts.
  p.y[0] = 1.5;
  contact_forces_scalar<true>(p.view(), p.pair(), 0, 1, shifts, law, 0.05, none);
  EXPECT_EQ(p.hx, 0.0);
  EXPECT_EQ(p.hy, 0.0);
  EXPECT_EQ(p.fx, 0.0);
}

TEST(TangentialForce, DampflagZeroAndSetupEvaluationLeaveHistoryAsLammpsDoes) {
  OnePair p;
  p.y[0] = 0.99;
  p.vx[0] = 1e-3;
  ContactLaw law{1.0, 0.5, 1.0, 1.0, 1.0, false, true};
  const ShiftTable shifts = ShiftTable::make(100, 100, 0, 0);
  LastSample hook;
  // Setup evaluation: no increment of the history, only the dashpot (here switched off).
  contact_forces_scalar<false>(p.view(), p.pair(), 0, 1, shifts, law, 0.05, hook);
  EXPECT_EQ(p.hx, 0.0);
  EXPECT_EQ(hook.s.ftx, 0.0);
  contact_forces_scalar<true>(p.view(), p.pair(), 0, 1, shifts, law, 0.05, hook);
  EXPECT_DOUBLE_EQ(hook.s.ftx, -0.5 * 1e-3 * 0.05);  // spring only: dampflag 0
  EXPECT_EQ(ContactLaw::lammps_default_kt(1.0), 2.0 / 7.0);
  EXPECT_EQ(ContactLaw::lammps_default_gamma_t(3.0), 1.5);
}

TEST(TangentialForce, RollingWithoutSlipHasNoTangentialVelocity) {
  // v_t uses the full radii: i moving +x while both spin so that the contact points move
  // together gives v_t = 0 (R_i w_i + R_j w_j = -v_x for n = (0,1)).
  OnePair p;
  p.y[0] = 0.99;
  p.vx[0] = 2e-3;
  p.w[0] = -2e-3;  // R_i w_i + R_j w_j = 0.5 * (-2e-3) * 2 = -2e-3
  p.w[1] = -2e-3;
  const ContactLaw law{1.0, 0.5, 1.0, 1.0, 1.0, true, true};
  const ShiftTable shifts = ShiftTable::make(100, 100, 0, 0);
  LastSample hook;
  contact_forces_scalar<true>(p.view(), p.pair(), 0, 1, shifts, law, 0.05, hook);
  EXPECT_NEAR(hook.s.vtx, 0.0, 1e-18);
  EXPECT_NEAR(hook.s.vty, 0.0, 1e-18);
}

}  // namespace
}  // namespace dstmd
