// Fixture of the include-direction check: kernels and neighbour are of one rank.
#pragma once
#include <dstmd/neighbour/verlet_list.hpp>
