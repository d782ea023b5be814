// libFuzzer target for the BVH reader: any bytes either parse or raise pe::InputError; anything else (a crash,
// a sanitizer report, another exception) is a finding. Whatever parses must also survive write -> read unchanged.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <sstream>
#include <string>

#include "errors.hpp"
#include "motion/bvh.hpp"

namespace {

bool same_clip(const pe::motion::Clip& a, const pe::motion::Clip& b) {
    if (a.joints.size() != b.joints.size() || a.frame_time != b.frame_time || a.frame_count != b.frame_count ||
        a.motion != b.motion)
        return false;
    for (std::size_t i = 0; i < a.joints.size(); ++i) {
        const pe::motion::Joint& x = a.joints[i];
        const pe::motion::Joint& y = b.joints[i];
        if (x.name != y.name || x.parent != y.parent || x.end_site != y.end_site || x.channels != y.channels ||
            x.offset != y.offset)
            return false;
    }
    return true;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    pe::motion::Clip clip;
    try {
        std::istringstream in(std::string(reinterpret_cast<const char*>(data), size));
        clip = pe::motion::read_bvh(in);
    } catch (const pe::InputError&) {
        return 0;
    }
    std::ostringstream written;
    pe::motion::write_bvh(written, clip);
    std::istringstream again(written.str());
    if (!same_clip(pe::motion::read_bvh(again), clip)) std::abort();
    return 0;
}
