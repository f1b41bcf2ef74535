// Fixture of the include-direction check: core must not include the engine.
#pragma once
#include <dstmd/core/particles.hpp>
#include <dstmd/engine/simulation.hpp>
