#include "pipeline_cache.hpp"

#include <unistd.h>

#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iomanip>
#include <iterator>
#include <sstream>
#include <system_error>

namespace pe::vk {
namespace {

std::optional<std::filesystem::path> cache_folder() {
    const char* setting = std::getenv("POPENGINE_PIPELINE_CACHE");
    if (setting && std::strcmp(setting, "off") == 0) return std::nullopt;
    const char* xdg = std::getenv("XDG_CACHE_HOME");
    if (xdg && *xdg) return std::filesystem::path(xdg) / "popengine";
    const char* home = std::getenv("HOME");
    if (home && *home) return std::filesystem::path(home) / ".cache" / "popengine";
    return std::nullopt;
}

std::uint32_t read_u32(const std::vector<std::uint8_t>& data, std::size_t at) {
    std::uint32_t value;
    std::memcpy(&value, data.data() + at, 4);
    return value;
}

std::vector<std::uint8_t> read_file(const std::filesystem::path& file) {
    std::ifstream in(file, std::ios::binary);
    if (!in) return {};
    return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

}  // namespace

std::optional<std::filesystem::path> pipeline_cache_file(const PipelineCacheKey& key) {
    std::optional<std::filesystem::path> folder = cache_folder();
    if (!folder) return std::nullopt;
    std::ostringstream name;
    name << std::hex << std::setfill('0') << "pipelines-" << std::setw(4) << key.vendor_id << "-" << std::setw(4)
         << key.device_id << "-" << std::setw(8) << key.driver_version << "-";
    for (std::uint8_t byte : key.uuid) name << std::setw(2) << unsigned(byte);
    name << ".bin";
    return *folder / name.str();
}

bool pipeline_cache_data_fits(const std::vector<std::uint8_t>& data, const PipelineCacheKey& key) {
    // VkPipelineCacheHeaderVersionOne: header size, header version, vendor ID, device ID, then the UUID.
    const std::size_t header_bytes = 16 + VK_UUID_SIZE;
    if (data.size() < header_bytes) return false;
    const std::uint32_t stated_size = read_u32(data, 0);
    return stated_size >= header_bytes && stated_size <= data.size() &&
           read_u32(data, 4) == VK_PIPELINE_CACHE_HEADER_VERSION_ONE && read_u32(data, 8) == key.vendor_id &&
           read_u32(data, 12) == key.device_id && std::memcmp(data.data() + 16, key.uuid.data(), VK_UUID_SIZE) == 0;
}

PipelineCache::PipelineCache(const Functions& fn, VkDevice device, const PipelineCacheKey& key)
    : fn_(fn), device_(device), key_(key), file_(pipeline_cache_file(key)) {
    if (!file_) return;
    std::vector<std::uint8_t> data = read_file(*file_);
    loaded_ = pipeline_cache_data_fits(data, key_);
    VkPipelineCacheCreateInfo info{VK_STRUCTURE_TYPE_PIPELINE_CACHE_CREATE_INFO};
    info.initialDataSize = loaded_ ? data.size() : 0;
    info.pInitialData = loaded_ ? data.data() : nullptr;
    // A cache the driver refuses costs only compile time: run without one.
    if (fn_.vkCreatePipelineCache(device_, &info, nullptr, &cache_) != VK_SUCCESS) {
        cache_ = VK_NULL_HANDLE;
        loaded_ = false;
    }
}

PipelineCache::~PipelineCache() {
    if (cache_) fn_.vkDestroyPipelineCache(device_, cache_, nullptr);
}

void PipelineCache::save() const {
    if (!cache_ || !file_) return;
    std::size_t bytes = 0;
    if (fn_.vkGetPipelineCacheData(device_, cache_, &bytes, nullptr) != VK_SUCCESS || bytes == 0) return;
    std::vector<std::uint8_t> data(bytes);
    if (fn_.vkGetPipelineCacheData(device_, cache_, &bytes, data.data()) != VK_SUCCESS) return;
    data.resize(bytes);
    std::error_code error;
    std::filesystem::create_directories(file_->parent_path(), error);
    // A name of this process's own: concurrent runs (ctest -j) each rename a whole file over the old one.
    const std::filesystem::path temporary = file_->string() + ".tmp." + std::to_string(::getpid());
    {
        std::ofstream out(temporary, std::ios::binary | std::ios::trunc);
        out.write(reinterpret_cast<const char*>(data.data()), std::streamsize(data.size()));
        out.close();
        if (out.fail()) {
            std::filesystem::remove(temporary, error);
            return;
        }
    }
    std::filesystem::rename(temporary, *file_, error);
    if (error) std::filesystem::remove(temporary, error);
}

}  // namespace pe::vk
