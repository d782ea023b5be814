// The program's own ga.hpp: popengine's headers must not include it in place of ga/ga.hpp.
#pragma once
#define INSTALL_CONSUMER_GA_HPP
namespace consumer {
inline int generations() { return 1; }
}
