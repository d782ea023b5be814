#include "motion/reference.hpp"

#include <algorithm>
#include <cmath>

namespace pe::motion {

float Reference::largest_increment() const {
    float largest = 0.0f;
    for (std::uint32_t f = 0; f < frames; ++f)
        for (std::uint32_t t = 0; t < transforms(); ++t) largest = std::max(largest, std::abs(increment(f, t)));
    return largest;
}

}  // namespace pe::motion
