// The program's own errors.hpp: popengine's headers must not include it in place of theirs.
#pragma once
#define INSTALL_CONSUMER_ERRORS_HPP
namespace consumer {
struct Error {
    int code;
};
}
