#include <dstmd/engine/time_step_stability.hpp>

#include <fmt/format.h>

#include <cmath>
#include <limits>

namespace dstmd {

double OscillatorMode::dt_limit() const {
  const double w2 = omega_squared, g = damping_rate;
  if (w2 > 0.0) return (std::sqrt(g * g + 4.0 * w2) - g) / w2;
  if (g > 0.0) return 2.0 / g;  // pure damping: |1 - g dt| < 1
  return std::numeric_limits<double>::infinity();
}

double OscillatorMode::contact_time() const {
  const double wd2 = omega_squared - 0.25 * damping_rate * damping_rate;
  if (!(wd2 > 0.0)) return std::numeric_limits<double>::infinity();
  return M_PI / std::sqrt(wd2);
}

double ContactStability::dt_limit() const {
  return std::fmin(normal.dt_limit(), tangential.dt_limit());
}

const char* ContactStability::limiting_mode() const {
  return tangential.dt_limit() < normal.dt_limit() ? "tangential" : "normal";
}

ContactStability contact_stability(const ContactLaw& law, InertiaShape shape,
                                   double viscous_damping, double mass_a, double mass_b) {
  const double inv_m_eff = 1.0 / mass_a + 1.0 / mass_b;
  // Rotations add R^2 / I = 1 / (c m) per particle to the tangential inverse mass.
  const double rotation = 1.0 + 1.0 / inertia_factor(shape);
  ContactStability s;
  s.normal.omega_squared = law.kn * inv_m_eff;
  s.normal.damping_rate = law.mass_weighted_damping ? law.gamma_n : law.gamma_n * inv_m_eff;
  s.normal.damping_rate += 0.5 * viscous_damping * inv_m_eff;
  s.tangential.omega_squared = law.kt * rotation * inv_m_eff;
  const double gt = law.effective_gamma_t();
  s.tangential.damping_rate = law.mass_weighted_damping ? gt * rotation : gt * rotation * inv_m_eff;
  return s;
}

ContactStability lightest_contact_stability(const Particles& p, const ContactLaw& law,
                                            InertiaShape shape, double viscous_damping) {
  if (p.size() < 2) throw std::invalid_argument("contact stability needs two particles");
  double lightest = std::numeric_limits<double>::infinity(), second = lightest;
  for (std::size_t a = 0; a < p.size(); ++a) {
    const double m = p.mass[a];
    if (m < lightest) {
      second = lightest;
      lightest = m;
    } else if (m < second) {
      second = m;
    }
  }
  return contact_stability(law, shape, viscous_damping, lightest, second);
}

std::string unstable_time_step_message(const ContactStability& s, double dt) {
  return fmt::format(
      "dt = {:g} is not below {:.4g}, the velocity-Verlet stability limit of one contact "
      "between the two lightest particles ({} mode; normal mode {:.4g}, tangential mode "
      "{:.4g}): every contact would gain energy and the run would blow up. The contact "
      "lasts t_c = {:.4g}; a collision's integration error grows linearly with dt / t_c (the "
      "paper's dt = 0.05 is t_c / 41: restitution 2 % below the analytic value, "
      "bench/RESULTS.md section 9)",
      dt, s.dt_limit(), s.limiting_mode(), s.normal.dt_limit(), s.tangential.dt_limit(),
      s.normal.contact_time());
}

void require_stable_time_step(const Particles& p, const ContactLaw& law, InertiaShape shape,
                              double viscous_damping, double dt) {
  if (p.size() < 2) return;
  const ContactStability s = lightest_contact_stability(p, law, shape, viscous_damping);
  if (!(dt < s.dt_limit())) throw std::invalid_argument(unstable_time_step_message(s, dt));
}

std::size_t first_non_finite(const Particles& p) {
  for (std::size_t a = 0; a < p.size(); ++a) {
    if (!std::isfinite(p.x[a]) || !std::isfinite(p.y[a]) || !std::isfinite(p.vx[a]) ||
        !std::isfinite(p.vy[a]) || !std::isfinite(p.omega[a]))
      return a;
  }
  return p.size();
}

}  // namespace dstmd
