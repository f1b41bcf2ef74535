// Several analysis hooks in one force evaluation (ARCHITECTURE.md, "Analysis hooks").
//
//   GlobalObservablesHook global(n);
//   StripStressHook strips(sim.box());
//   ParticleStressHook per_particle(n);
//   CompositeHook hooks(global, strips, per_particle);
//   sim.step(hooks);
//
// The composite holds references and forwards every sample, and the box of the evaluation
// (begin_evaluation, for members that take it), to each member in the order given. Members that are not enabled (NoHook) are skipped at compile time; a composite of
// disabled hooks is itself disabled, so the kernel records nothing.
#pragma once

#include <cstddef>
#include <tuple>
#include <type_traits>
#include <utility>

#include <dstmd/core/contact_sample.hpp>
#include <dstmd/core/lees_edwards_box.hpp>

namespace dstmd {

/// A hook "takes the evaluation box" when it has
///   void begin_evaluation(const LeesEdwardsBox& box);
/// which the Simulation calls with its box before every force evaluation the hook observes
/// (dt, boundary velocity: the values of that evaluation, even if the rate changes later).
template <class Hook, class = void>
struct takes_evaluation_box : std::false_type {};
template <class Hook>
struct takes_evaluation_box<Hook, std::void_t<decltype(std::declval<Hook&>().begin_evaluation(
                                      std::declval<const LeesEdwardsBox&>()))>>
    : std::true_type {};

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
  void begin_evaluation(const LeesEdwardsBox& box) {
    std::apply([&box](auto&... h) { (forward_box(h, box), ...); }, hooks_);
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
  template <class H>
  static void forward_box(H& h, const LeesEdwardsBox& box) {
    if constexpr (H::enabled && takes_evaluation_box<H>::value) h.begin_evaluation(box);
  }
  std::tuple<Hooks&...> hooks_;
};

template <class... Hooks>
CompositeHook(Hooks&...) -> CompositeHook<Hooks...>;

}  // namespace dstmd
