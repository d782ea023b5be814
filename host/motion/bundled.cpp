#include "bundled.hpp"

#include <sstream>

namespace pe::motion {

Clip bundled_walk() {
    std::istringstream in{std::string(bundled_walk_bvh())};
    return read_bvh(in);
}

}  // namespace pe::motion
