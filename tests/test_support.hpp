// Helpers shared by the tests: paths and small scene builders.
#pragma once

#include <string>

#include "particles.hpp"

namespace dstmd::test {

/// The repository root (for profiles/ and tests/data/).
std::string source_dir();
/// ../shared/reference/... relative to the repository (as laid out for sessions and CI).
std::string shared_reference_dir();
/// A fresh empty temporary directory, unique per call.
std::string make_temp_dir(const std::string& tag);

/// n particles with ids 1..n, radius r, mass pi r^2, at rest at the given positions.
Particles make_particles(std::size_t n, double r);

}  // namespace dstmd::test
