// Per-contact samples collected by a kernel at sampling steps, replayed afterwards into the
// user's analysis hook (so the vector kernels need not know the hook type, and the hooked
// force evaluation computes exactly the forces of the unhooked one).
#pragma once

#include <cstddef>
#include <vector>

#include <dstmd/core/contact_law.hpp>
#include <dstmd/core/contact_sample.hpp>
#include <dstmd/kernels/contact/contact_kernel_scalar.hpp>

namespace dstmd {

/// The samples of one block of pairs. A kernel only stores into room made before it runs
/// (prepare: a pair gives at most one sample), so that kernels never allocate: an
/// allocator's slow path emitted from a per-ISA translation unit could be the copy the
/// linker picks for every caller (tests/kernels/check_isa_confinement.sh).
class ContactSampleBuffer {
 public:
  /// A read-only range of stored samples.
  template <class Sample>
  class Samples {
   public:
    Samples(const Sample* first, std::size_t count) : first_(first), count_(count) {}
    const Sample* begin() const { return first_; }
    const Sample* end() const { return first_ + count_; }
    std::size_t size() const { return count_; }
    bool empty() const { return count_ == 0; }
    const Sample& operator[](std::size_t k) const { return first_[k]; }

   private:
    const Sample* first_;
    std::size_t count_;
  };

  /// Empty, with room for the samples of `pairs` pairs (called outside the kernels).
  void prepare(std::size_t pairs) {
    if (contacts_.size() < pairs) {
      contacts_.resize(pairs);
      separations_.resize(pairs);
    }
    contact_count_ = separation_count_ = 0;
  }
  void add(const ContactSample& s) { contacts_[contact_count_++] = s; }
  void add(const SeparationSample& s) { separations_[separation_count_++] = s; }
  Samples<ContactSample> contacts() const { return {contacts_.data(), contact_count_}; }
  Samples<SeparationSample> separations() const {
    return {separations_.data(), separation_count_};
  }
  /// Call hook.contact / hook.separation for every sample, in pair order.
  template <class Hook>
  void replay(Hook& hook) const {
    for (const ContactSample& s : contacts()) hook.contact(s);
    for (const SeparationSample& s : separations()) hook.separation(s);
  }

 private:
  std::vector<ContactSample> contacts_;
  std::vector<SeparationSample> separations_;
  std::size_t contact_count_ = 0, separation_count_ = 0;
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
        out->add(SeparationSample{c + l, pairs.i[c + l], pairs.j[c + l],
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
    out->add(s);
  }
}

/// Hook that records into a buffer (lets the scalar kernel fill the same buffer).
struct SampleRecorder {
  static constexpr bool enabled = true;
  ContactSampleBuffer* buffer;
  void contact(const ContactSample& s) { buffer->add(s); }
  void separation(const SeparationSample& s) { buffer->add(s); }
};

}  // namespace dstmd
