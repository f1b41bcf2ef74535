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

ContactKernelFn select_contact_kernel(KernelIsa isa, bool update, Recording recording) {
#define DSTMD_PICK(name)                                                                  \
  switch (recording) {                                                                    \
    case Recording::samples:                                                              \
      return update ? contact_kernel_##name##_update_record                              \
                    : contact_kernel_##name##_setup_record;                               \
    case Recording::observations:                                                         \
      return update ? contact_kernel_##name##_update_observe                             \
                    : contact_kernel_##name##_setup_observe;                              \
    default:                                                                              \
      return update ? contact_kernel_##name##_update : contact_kernel_##name##_setup;    \
  }
  switch (resolve_isa(isa)) {
    case KernelIsa::avx512: DSTMD_PICK(avx512);
    case KernelIsa::avx2: DSTMD_PICK(avx2);
    case KernelIsa::sse2: DSTMD_PICK(sse2);
    default: DSTMD_PICK(reference);
  }
#undef DSTMD_PICK
}

}  // namespace dstmd
