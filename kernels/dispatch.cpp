#include <dstmd/kernels/dispatch.hpp>

#include <stdexcept>

namespace dstmd {

bool isa_available(KernelIsa isa) {
  switch (isa) {
    case KernelIsa::automatic:
    case KernelIsa::reference:
    case KernelIsa::sse2:
      return true;
    case KernelIsa::avx2:
      return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
    case KernelIsa::avx512:
      return __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512dq");
  }
  return false;
}

KernelIsa best_available_isa() {
  if (isa_available(KernelIsa::avx512)) return KernelIsa::avx512;
  if (isa_available(KernelIsa::avx2)) return KernelIsa::avx2;
  return KernelIsa::sse2;
}

KernelIsa resolve_isa(KernelIsa isa) {
  if (isa == KernelIsa::automatic) return best_available_isa();
  if (!isa_available(isa))
    throw std::invalid_argument(std::string("this CPU cannot run the ") + isa_name(isa) +
                                " contact kernel");
  return isa;
}

std::size_t isa_width(KernelIsa isa) {
  switch (isa) {
    case KernelIsa::avx512: return 8;
    case KernelIsa::avx2: return 4;
    case KernelIsa::sse2: return 2;
    default: return 1;
  }
}

const char* isa_name(KernelIsa isa) {
  switch (isa) {
    case KernelIsa::automatic: return "auto";
    case KernelIsa::reference: return "reference";
    case KernelIsa::sse2: return "sse2";
    case KernelIsa::avx2: return "avx2";
    case KernelIsa::avx512: return "avx512";
  }
  return "?";
}

KernelIsa parse_isa(const std::string& name) {
  for (KernelIsa k : {KernelIsa::automatic, KernelIsa::reference, KernelIsa::sse2,
                      KernelIsa::avx2, KernelIsa::avx512})
    if (name == isa_name(k)) return k;
  throw std::invalid_argument("unknown kernel '" + name +
                              "' (expected auto, reference, sse2, avx2 or avx512)");
}

KernelSet select_kernels(KernelIsa isa) {
  KernelSet k;
  k.isa = resolve_isa(isa);
#define DSTMD_SET(name, pass)                             \
  k.update = contact_kernel_##name##_update;              \
  k.setup = contact_kernel_##name##_setup;                \
  k.update_record = contact_kernel_##name##_update_record; \
  k.setup_record = contact_kernel_##name##_setup_record;   \
  k.update_observe = contact_kernel_##name##_update_observe; \
  k.setup_observe = contact_kernel_##name##_setup_observe; \
  k.particle_pass = pass;                                 \
  break;
  switch (k.isa) {
    case KernelIsa::avx512: DSTMD_SET(avx512, particle_pass_avx512)
    case KernelIsa::avx2: DSTMD_SET(avx2, particle_pass_avx2)
    case KernelIsa::sse2: DSTMD_SET(sse2, particle_pass_baseline)
    default: DSTMD_SET(reference, particle_pass_baseline)
  }
#undef DSTMD_SET
  return k;
}

ContactKernelFn select_contact_kernel(KernelIsa isa, bool update, Recording recording) {
  return select_kernels(isa).contact(update, recording);
}

ParticlePassFn select_particle_pass(KernelIsa isa) { return select_kernels(isa).particle_pass; }

}  // namespace dstmd
