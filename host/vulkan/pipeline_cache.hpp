// A VkPipelineCache kept on disk between runs, so that a run does not compile its shaders again: the pipelines
// of a run are most of its set-up on lavapipe. One file per device and driver, in $XDG_CACHE_HOME/popengine
// (else ~/.cache/popengine); POPENGINE_PIPELINE_CACHE=off disables it.
#pragma once
#include <array>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <vector>

#include "functions.hpp"

namespace pe::vk {

// What the file is keyed by and what its Vulkan header must name.
struct PipelineCacheKey {
    std::uint32_t vendor_id = 0;
    std::uint32_t device_id = 0;
    std::uint32_t driver_version = 0;
    std::array<std::uint8_t, VK_UUID_SIZE> uuid{};
};

// The file for `key`; nullopt where the cache is off or there is no cache folder (no XDG_CACHE_HOME, no HOME).
std::optional<std::filesystem::path> pipeline_cache_file(const PipelineCacheKey& key);

// True where `data` starts with a VkPipelineCacheHeaderVersionOne that names this key's vendor, device and UUID:
// anything else (truncated, corrupt, another device's or driver's) is not handed to the driver.
bool pipeline_cache_data_fits(const std::vector<std::uint8_t>& data, const PipelineCacheKey& key);

class PipelineCache {
public:
    PipelineCache(const Functions& fn, VkDevice device, const PipelineCacheKey& key);
    ~PipelineCache();
    PipelineCache(const PipelineCache&) = delete;
    PipelineCache& operator=(const PipelineCache&) = delete;

    VkPipelineCache handle() const { return cache_; }
    // True where a file for this device was found, fitted its header and seeded the cache.
    bool loaded() const { return loaded_; }
    // Writes the cache's data to its file atomically (a temporary file renamed over it). Failure to write (a
    // read-only home) costs only the next run's compile, so it is not an error.
    void save() const;

private:
    const Functions& fn_;
    VkDevice device_;
    PipelineCacheKey key_;
    std::optional<std::filesystem::path> file_;
    VkPipelineCache cache_ = VK_NULL_HANDLE;
    bool loaded_ = false;
};

}  // namespace pe::vk
