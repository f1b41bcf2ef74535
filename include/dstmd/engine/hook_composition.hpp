// Several analysis hooks in one force evaluation (ARCHITECTURE.md, "Analysis hooks").
//
//   GlobalObservablesHook global(n, vb, dt);
//   StripStressHook strips(sim.box());
//   ParticleStressHook per_particle(n);
//   CompositeHook hooks(global, strips, per_particle);
//   sim.step(hooks);
//
// The composite holds references and forwards every sample to each member in the order
// given. Members that are not enabled (NoHook) are skipped at compile time; a composite of
// disabled hooks is itself disabled, so the kernel records nothing.
#pragma once

#include <cstddef>
#include <tuple>

#include <dstmd/core/contact_sample.hpp>

namespace dstmd {

template <class... Hooks>
class CompositeHook {
 public:
  static constexpr bool enabled = (false || ... || Hooks::enabled);

  explicit CompositeHook(Hooks&... hooks) : hooks_(hooks...) {}

  void contact(const ContactSample& s) {
    std::apply([&s](auto&... h) { (forward_contact(h, s), ...); }, hooks_);
  }
  void separation(const SeparationSample& s) {
    std::apply([&s](auto&... h) { (forward_separation(h, s), ...); }, hooks_);
  }

  /// The k-th member.
  template <std::size_t K>
  auto& get() {
    return std::get<K>(hooks_);
  }

 private:
  template <class H>
  static void forward_contact(H& h, const ContactSample& s) {
    if constexpr (H::enabled) h.contact(s);
  }
  template <class H>
  static void forward_separation(H& h, const SeparationSample& s) {
    if constexpr (H::enabled) h.separation(s);
  }
  std::tuple<Hooks&...> hooks_;
};

template <class... Hooks>
CompositeHook(Hooks&...) -> CompositeHook<Hooks...>;

}  // namespace dstmd
