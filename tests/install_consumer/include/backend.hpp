// The program's own backend.hpp: popengine's headers must not include it in place of theirs.
#pragma once
#define INSTALL_CONSUMER_BACKEND_HPP
namespace consumer {
inline const char* backend_name() { return "the program's backend"; }
}
