// Every installed popengine header, then the program's own headers of the same short names: none of popengine's
// may have included the program's (CMakeLists.txt). Runs a problem's name through the library to link it.
#include "every_popengine_header.hpp"

#if defined(INSTALL_CONSUMER_BACKEND_HPP) || defined(INSTALL_CONSUMER_ERRORS_HPP) || \
    defined(INSTALL_CONSUMER_GA_HPP) || defined(INSTALL_CONSUMER_THREAD_POOL_HPP)
#error "a popengine header included one of the program's own headers"
#endif

#include <cstdio>
#include <string_view>

#include "backend.hpp"
#include "errors.hpp"
#include "ga.hpp"
#include "thread_pool.hpp"
#include <popengine_problems/probe.hpp>

int main() {
    const consumer::Error none{0};
    const bool named = std::string_view(pe::problems::probe().name) == "probe" &&
                       std::string_view(pe::problems::sphere().name) == "sphere";
    std::printf("%s, %d generation(s), %d thread(s): %s\n", consumer::backend_name(), consumer::generations(),
                consumer::threads(), named ? "popengine's problems found" : "wrong problem names");
    return named ? none.code : 1;
}
