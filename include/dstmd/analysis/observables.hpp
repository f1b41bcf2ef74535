// Global observables of one step (SPEC.md section 4), measured by an analysis hook inside
// the force loop of that step plus a pass over the particles after the step.
//
// Usage (what the driver does at sampling steps):
//   GlobalObservablesHook hook(sim.particles().size());
//   sim.step(hook);                           // the hook takes dt and rate Ly of this step
//   GlobalObservables g = hook.finish(sim);
#pragma once

#include <cstdint>
#include <cstdio>
#include <optional>
#include <string>
#include <vector>

#include <dstmd/kernels/recording/contact_observables.hpp>
#include <dstmd/core/contact_sample.hpp>
#include <dstmd/core/tensor2.hpp>
#include <dstmd/engine/simulation.hpp>

namespace dstmd {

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

/// The global observables of one step. Two ways to feed it:
/// - in the kernel (what Simulation::step does with this hook alone): the recording kernel
///   writes each 512-pair chunk's ContactSums and power records (kernels/
///   contact_observables.hpp) through begin_kernel_observation() ... end_kernel_observation();
///   chunk sums are added in chunk order, so the result is the same for any thread count;
/// - one sample at a time (contact(), separation()), e.g. inside a CompositeHook.
/// Both give the same observables up to rounding (the vector kernels sum lane-wise).
/// A hook describes one force evaluation: reset() it before the next (observing a second
/// evaluation in the kernel without reset() throws std::logic_error). The box quantities of
/// that evaluation (dt, for dissipation as a power; the boundary velocity, for the images'
/// velocity) come from the Simulation that runs it (begin_evaluation), so that a shear rate
/// changed between steps is seen.
class GlobalObservablesHook {
 public:
  static constexpr bool enabled = true;
  explicit GlobalObservablesHook(std::size_t n_particles);
  /// Called by the Simulation before the evaluation (takes_evaluation_box,
  /// hook_composition.hpp); a hook fed by another one must be given it the same way.
  void begin_evaluation(const LeesEdwardsBox& box);
  void contact(const ContactSample& s);
  void separation(const SeparationSample& s) { observe_separation(s, total_); }
  /// Forget the accumulated sample and the evaluation's box, keeping the storage: a hook
  /// reused across sampling steps allocates nothing after the first.
  void reset();

  // In-kernel observation (observes_in_kernel, simulation.hpp). open_chunk() is called on
  // the thread that runs the chunk's kernel, with the chunk's pair count, and gives the
  // kernel its destination; close_chunk() after the kernel.
  void ensure_fresh() const;  ///< throws std::logic_error if it holds an evaluation
  void begin_kernel_observation(std::size_t chunks, int threads);
  ObservationTarget open_chunk(std::size_t chunk, int thread, std::size_t pairs);
  void close_chunk(std::size_t chunk);
  void end_kernel_observation();

  /// Call after the step (before the list changes: the power records name pairs of the
  /// Verlet list): kinetic parts, powers with the full-step velocities, 1/A. Throws
  /// std::logic_error if no evaluation was observed (no begin_evaluation since reset()).
  GlobalObservables finish(const Simulation& sim) const;

 private:
  /// A range of power records, in pair order: records of one chunk, or the serial ones.
  struct Segment {
    const PowerRecords* records;
    std::size_t begin, end;
  };

  /// The observed evaluation's box quantities, from begin_evaluation().
  struct EvaluationBox {
    double boundary_velocity, dt;
  };
  std::optional<EvaluationBox> box_;
  std::size_t n_particles_ = 0;
  ContactSums total_;             ///< serial contacts, then (end_kernel_observation) the chunks
  PowerRecords serial_records_;   ///< records of the serial interface
  std::vector<ContactSums> chunk_sums_;
  std::vector<PowerRecords> thread_records_;  ///< one per thread, its chunks in order
  std::vector<Segment> chunk_segments_;
  std::size_t used_chunks_ = 0;
  /// finish()'s per-thread contact counters (scratch kept between samples).
  mutable std::vector<std::vector<std::int32_t>> counts_;
};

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
  std::string path_;
  std::FILE* f_ = nullptr;
};

}  // namespace dstmd
