// Fuzz target: profile text through parse_profile. An accepted profile must resolve
// (resolved_profile_toml) to a text that parses again and resolves to itself. Accepted
// outcomes: that, or an InputError; anything else is a bug.
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "fuzz_support.hpp"
#include <dstmd/core/input_error.hpp>
#include <dstmd/app/profile.hpp>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace dstmd;
  const std::string text(reinterpret_cast<const char*>(data), size);
  std::string resolved;
  try {
    resolved = resolved_profile_toml(parse_profile(text, "fuzz.toml", "/fuzz"));
  } catch (const InputError&) {
    return 0;
  } catch (const std::exception& e) {
    fuzz::unexpected("fuzz_profile", e);
  }
  try {
    const std::string again =
        resolved_profile_toml(parse_profile(resolved, "fuzz.toml", "/fuzz"));
    if (again != resolved) {
      std::fprintf(stderr, "resolved profile is not a fixed point:\n%s\n---\n%s\n",
                   resolved.c_str(), again.c_str());
      std::abort();
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "resolved profile does not parse: %s\n%s\n", e.what(), resolved.c_str());
    std::abort();
  }
  return 0;
}
