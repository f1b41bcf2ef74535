// Global observables of one step (SPEC.md section 4), measured by an analysis hook inside
// the force loop of that step plus a pass over the particles after the step.
//
// Usage (what the driver does at sampling steps):
//   GlobalObservablesHook hook(sim.particles().size(), sim.box().boundary_velocity(), dt);
//   sim.step(hook);
//   GlobalObservables g = hook.finish(sim);
#pragma once

#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

#include "contact_sample.hpp"
#include "simulation.hpp"

namespace dstmd {

/// Tensor components in the order xx, xy, yx, yy.
struct Tensor2 {
  double xx = 0, xy = 0, yx = 0, yy = 0;
};

struct GlobalObservables {
  std::int64_t step = 0;
  double time = 0, strain = 0, offset = 0;
  Tensor2 stress_normal;      ///< -(1/A) sum_c r_a f^n_b (symmetric)
  Tensor2 stress_tangential;  ///< -(1/A) sum_c r_a f^t_b (xy and yx differ)
  Tensor2 stress_kinetic;     ///< -(1/A) sum_i m u_a u_b, u = v - U(y), U from strips
  double pressure = 0, pressure_normal = 0, pressure_tangential = 0, pressure_kinetic = 0;
  std::int64_t contacts = 0;
  double coordination = 0;              ///< 2 N_c / N
  double coordination_no_rattlers = 0;  ///< over particles with >= 2 contacts
  std::int64_t rattlers = 0;
  double kinetic_energy = 0, rotational_energy = 0;  ///< lab frame
  double elastic_energy_normal = 0, elastic_energy_tangential = 0;
  double granular_temperature = 0;      ///< (1/2N) sum m |v - U(y)|^2
  double injected_power = 0;            ///< boundary power: sum_c ky_c rate Ly f^c_x
  // Dissipation as powers, each force of this step times the relative velocity of this
  // (full) step, the pairing that velocity Verlet's energy budget uses; with these the
  // balance work = dE + dissipation closes to O(dt^2).
  double dissipation_normal = 0;        ///< normal dashpot, ~ sum m_eff gamma_n v_n^2
  double dissipation_tangential = 0;    ///< tangential dashpot, ~ sum m_eff gamma_t |v_t|^2
  /// Everything else the tangential spring loses: Coulomb resets, projection of the
  /// history onto the rotated contact plane, histories discarded at separation. It is
  /// -F_t.v_t - dU_t/dt - tangential dashpot, U_t = kt |xi|^2 / 2 summed over contacts.
  double dissipation_sliding = 0;
  /// Change of the tangential spring energy over the last step (interval quantity; the
  /// powers above are point values at this step). dissipation_sliding contains -it/dt.
  double tangential_spring_energy_change = 0;
  double torque_mean = 0;               ///< (1/N) sum_i tau_i
};

/// Column names of the CSV time series, in write order.
const std::vector<std::string>& observable_columns();

class GlobalObservablesHook {
 public:
  static constexpr bool enabled = true;
  /// dt: the time step (dissipation is reported as a power).
  GlobalObservablesHook(std::size_t n_particles, double boundary_velocity, double dt);
  void contact(const ContactSample& s) { accumulate(total_, s); }
  void separation(const SeparationSample& s) { discard(total_, s); }
  /// Forget the accumulated sample, keeping the storage: a hook reused across sampling
  /// steps allocates nothing after the first.
  void reset();

  // Chunked accumulation (takes_chunks, contact_sample_buffer.hpp): chunk parts are
  // added to the total in chunk order by end_chunks().
  void begin_chunks(std::size_t chunks);
  void contact(std::size_t chunk, const ContactSample& s) { accumulate(chunks_[chunk], s); }
  void separation(std::size_t chunk, const SeparationSample& s) { discard(chunks_[chunk], s); }
  void end_chunks();

  /// Call after the step: kinetic parts, powers with the full-step velocities, 1/A.
  GlobalObservables finish(const Simulation& sim) const;

 private:
  /// What finish() needs of a contact to evaluate powers with the full-step velocities:
  /// in the velocity-Verlet energy budget a force evaluated at step n does work with the
  /// velocity of step n, while the force law itself used the half-step velocity.
  struct PowerRecord {
    std::int32_t i, j, ky;
    double nx, ny;
    double normal_damping;      ///< c_n v_n (half step): damping force on i is -this * n
    double ftx, fty;            ///< tangential force on i
    double damp_tx, damp_ty;    ///< tangential dashpot force on i, -c_t v_t (half step)
  };
  /// Contact sums of the whole list (total_) or of one chunk of it.
  struct Sums {
    Tensor2 sn, st;
    double injected = 0, en = 0, et = 0, spring_change = 0, discarded = 0;
    std::int64_t contacts = 0;
    std::vector<PowerRecord> records;  ///< in pair order
    void clear_keeping_storage();
    void add_sums(const Sums& o);      ///< the scalar and tensor sums (not the records)
  };
  inline void accumulate(Sums& sums, const ContactSample& s) const;
  static void discard(Sums& sums, const SeparationSample& s) {
    // The discarded history takes its spring energy with it.
    sums.discarded += 0.5 * s.kt * (s.xi_x * s.xi_x + s.xi_y * s.xi_y);
  }

  double boundary_velocity_ = 0, dt_step_ = 1;
  std::size_t n_particles_ = 0;
  Sums total_;                ///< serial contacts, then (end_chunks) the chunk sums
  std::vector<Sums> chunks_;  ///< records of chunked samples stay here, in chunk order
  std::size_t used_chunks_ = 0;
};

inline void GlobalObservablesHook::accumulate(Sums& a, const ContactSample& s) const {
  // Stress -(1/A) sum r_a f_b: the sign and 1/A are applied in finish().
  a.sn.xx += s.dx * s.fnx;
  a.sn.xy += s.dx * s.fny;
  a.sn.yx += s.dy * s.fnx;
  a.sn.yy += s.dy * s.fny;
  a.st.xx += s.dx * s.ftx;
  a.st.xy += s.dx * s.fty;
  a.st.yx += s.dy * s.ftx;
  a.st.yy += s.dy * s.fty;
  // Boundary power: j's image moves with vx_j + ky rate Ly; the force on it is -f.
  const int ky = static_cast<int>(s.shift) / 5 - 1;
  if (ky != 0) a.injected += ky * boundary_velocity_ * (s.fnx + s.ftx);
  a.en += 0.5 * s.kn * s.overlap * s.overlap;
  const double xi2 = s.xi_x * s.xi_x + s.xi_y * s.xi_y;
  a.et += 0.5 * s.kt * xi2;
  a.spring_change += 0.5 * s.kt * (xi2 - (s.xi_old_x * s.xi_old_x + s.xi_old_y * s.xi_old_y));
  const double cn = s.damping_mass * s.gamma_n, ct = s.damping_mass * s.gamma_t;
  a.records.push_back(PowerRecord{s.i, s.j, ky, s.dx / s.r, s.dy / s.r, cn * s.vn, s.ftx,
                                  s.fty, -ct * s.vtx, -ct * s.vty});
  ++a.contacts;
}

/// CSV writer for the time series (header line, one row per sample, 17 digits).
class ObservablesWriter {
 public:
  ObservablesWriter(const std::string& path, bool overwrite, bool append = false);
  ~ObservablesWriter();
  ObservablesWriter(const ObservablesWriter&) = delete;
  ObservablesWriter& operator=(const ObservablesWriter&) = delete;
  void write(const GlobalObservables& g);
  void flush();

 private:
  std::FILE* f_ = nullptr;
};

}  // namespace dstmd
