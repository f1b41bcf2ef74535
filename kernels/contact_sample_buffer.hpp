// Per-contact samples collected by a kernel at sampling steps, replayed afterwards into the
// user's analysis hook (so the vector kernels need not know the hook type, and the hooked
// force evaluation computes exactly the forces of the unhooked one).
#pragma once

#include <cstddef>
#include <vector>

#include "contact_law.hpp"
#include "contact_sample.hpp"
#include "contact_kernel_scalar.hpp"

namespace dstmd {

struct ContactSampleBuffer {
  std::vector<ContactSample> contacts;
  std::vector<SeparationSample> separations;
  void clear() {
    contacts.clear();
    separations.clear();
  }
  /// Call hook.contact / hook.separation for every sample, in pair order.
  template <class Hook>
  void replay(Hook& hook) const {
    for (const ContactSample& s : contacts) hook.contact(s);
    for (const SeparationSample& s : separations) hook.separation(s);
  }
};

/// Lane values of one batch, stored so that touching lanes can become ContactSamples.
template <std::size_t W>
struct LaneValues {
  alignas(64) double dx[W], dy[W], r[W], overlap[W], fnx[W], fny[W], ftx[W], fty[W];
  alignas(64) double vn[W], vtx[W], vty[W], meff[W];
  alignas(64) double xi_old_x[W], xi_old_y[W], xi_trial_x[W], xi_trial_y[W], xi_x[W], xi_y[W];
  alignas(64) double torque_i[W], torque_j[W], touch[W], sliding[W];
};

template <std::size_t W>
inline void record_lanes(const PairView& pairs, std::size_t c, std::size_t lanes,
                         const LaneValues<W>& v, const ContactLaw& law,
                         ContactSampleBuffer* out) {
  for (std::size_t l = 0; l < lanes; ++l) {
    if (v.touch[l] == 0.0) {
      if (v.xi_old_x[l] != 0.0 || v.xi_old_y[l] != 0.0)
        out->separations.push_back(SeparationSample{c + l, pairs.i[c + l], pairs.j[c + l],
                                                    v.xi_old_x[l], v.xi_old_y[l], law.kt});
      continue;
    }
    ContactSample s;
    s.pair = c + l;
    s.i = pairs.i[c + l];
    s.j = pairs.j[c + l];
    s.shift = pairs.shift[c + l];
    s.dx = v.dx[l];
    s.dy = v.dy[l];
    s.r = v.r[l];
    s.overlap = v.overlap[l];
    s.kn = law.kn;
    s.fnx = v.fnx[l];
    s.fny = v.fny[l];
    s.ftx = v.ftx[l];
    s.fty = v.fty[l];
    s.vn = v.vn[l];
    s.vtx = v.vtx[l];
    s.vty = v.vty[l];
    s.damping_mass = v.meff[l];
    s.gamma_n = law.gamma_n;
    s.gamma_t = law.effective_gamma_t();
    s.kt = law.kt;
    s.xi_old_x = v.xi_old_x[l];
    s.xi_old_y = v.xi_old_y[l];
    s.xi_trial_x = v.xi_trial_x[l];
    s.xi_trial_y = v.xi_trial_y[l];
    s.xi_x = v.xi_x[l];
    s.xi_y = v.xi_y[l];
    s.sliding = v.sliding[l] != 0.0;
    s.torque_i = v.torque_i[l];
    s.torque_j = v.torque_j[l];
    out->contacts.push_back(s);
  }
}

/// Hook that records into a buffer (lets the scalar kernel fill the same buffer).
struct SampleRecorder {
  static constexpr bool enabled = true;
  ContactSampleBuffer* buffer;
  void contact(const ContactSample& s) { buffer->contacts.push_back(s); }
  void separation(const SeparationSample& s) { buffer->separations.push_back(s); }
};

}  // namespace dstmd
