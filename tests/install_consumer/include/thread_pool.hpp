// The program's own thread_pool.hpp: popengine's headers must not include it in place of theirs.
#pragma once
#define INSTALL_CONSUMER_THREAD_POOL_HPP
namespace consumer {
inline int threads() { return 1; }
}
