#include "shadow_memory.hpp"

#include <cstdlib>
#include <cstring>

namespace pe::vk {

bool discrete_memory_requested() {
    const char* value = std::getenv("POPENGINE_VULKAN_DISCRETE_MEMORY");
    return value && *value && std::strcmp(value, "0") != 0;
}

NonCoherentShadow::NonCoherentShadow(void* memory, std::size_t bytes)
    : memory_(static_cast<char*>(memory)), host_(memory_, memory_ + bytes), synced_(host_) {}

void NonCoherentShadow::flush() {
    for (std::size_t i = 0; i < host_.size(); ++i) {
        if (host_[i] != synced_[i]) memory_[i] = synced_[i] = host_[i];
    }
}

void NonCoherentShadow::invalidate() {
    std::memcpy(host_.data(), memory_, host_.size());
    synced_ = host_;
}

}  // namespace pe::vk
