// Test seam: lavapipe's memory is all host-visible and coherent, so the paths of a discrete GPU (staging copies,
// device-side gathers, flush and invalidate) never run there. POPENGINE_VULKAN_DISCRETE_MEMORY=1 makes the
// Context leave device buffers unmapped (mapped() is null: every path to them goes through staging copies and
// their barriers) and show upload and readback buffers through a shadow, as through a non-coherent cache: the
// host's writes reach the memory only at flush(), the device's reach the host only at invalidate(), so a missing
// one fails as on a discrete GPU.
#pragma once
#include <cstddef>
#include <vector>

namespace pe::vk {

// True when POPENGINE_VULKAN_DISCRETE_MEMORY is set to a non-zero value.
bool discrete_memory_requested();

class NonCoherentShadow {
public:
    NonCoherentShadow(void* memory, std::size_t bytes);
    void* host() { return host_.data(); }
    // The bytes the host changed since the last flush or invalidate reach the memory, and only those: as the dirty
    // lines of a cache are written back, not the clean ones.
    void flush();
    // The memory's contents replace the host's view; host writes not flushed are lost.
    void invalidate();

private:
    char* memory_;
    std::vector<char> host_;
    std::vector<char> synced_;   // the host's view as of the last flush or invalidate
};

}  // namespace pe::vk
