// A small Vulkan compute core in the manner of Kompute: a Context owns the instance and one device with its
// compute queue; Buffers are device memory of the type their use needs; a Pipeline is SPIR-V plus
// specialization constants, built once and cached by the Context; a Sequence records dispatches with barriers
// into one command buffer that is submitted as often as needed.
#pragma once
#include <array>
#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "../errors.hpp"
#include "device_time.hpp"
#include "functions.hpp"
#include "pipeline_cache.hpp"
#include "shadow_memory.hpp"

namespace pe::vk {

// Every Vulkan failure: no loader, no device, out of memory, a lost device. The message names the call and
// the VkResult.
class Error : public DeviceError {
public:
    explicit Error(const std::string& what, VkResult result = VK_SUCCESS) : DeviceError(what), result_(result) {}
    VkResult result() const { return result_; }

private:
    VkResult result_;
};

struct DeviceInfo {
    std::uint32_t index = 0;
    std::string name;
    VkPhysicalDeviceType type = VK_PHYSICAL_DEVICE_TYPE_OTHER;
    std::string driver;
    std::uint32_t api_version = 0;
    std::uint64_t max_storage_buffer_range = 0;
    std::uint64_t min_storage_buffer_offset_alignment = 0;
    std::uint64_t non_coherent_atom_bytes = 0;   // the granularity of flush and invalidate
    std::uint32_t max_workgroup_count_x = 0;
    std::uint32_t max_workgroup_invocations = 0;
    std::uint32_t max_shared_memory_bytes = 0;
    std::uint32_t max_push_constant_bytes = 0;
    std::uint64_t max_allocation_bytes = 0;
    std::uint64_t device_local_bytes = 0;   // the largest device-local heap
    std::uint32_t subgroup_size = 0;
    bool unified_memory = false;            // a memory type that is device-local and host-visible at once
    bool push_descriptors = false;
    // bufferDeviceAddress (core in Vulkan 1.2, required in 1.3): the breed shader reaches a whole population
    // through a pointer, since one population may exceed one storage binding.
    bool buffer_device_address = false;
    // Timestamps on the compute queue family popengine uses (its timestampValidBits, not the device-wide
    // timestampComputeAndGraphics, which a compute-only family may lack).
    bool timestamps = false;
    std::uint32_t timestamp_valid_bits = 0;
    double timestamp_period_ns = 0;
    bool has_compute_queue = false;
    PipelineCacheKey pipeline_cache_key;

    std::string type_name() const;
    bool usable() const { return push_descriptors && buffer_device_address && has_compute_queue; }
    // What usable() lacks, for messages: "" when usable.
    std::string missing() const;
};

// Test seam: POPENGINE_VULKAN_MINIMUM_LIMITS=1 returns `info` with the limits popengine reads lowered (alignments
// raised) to the Vulkan specification's required minimums (its "Required Limits" table), as every part of
// popengine then sees them: the tile plan, the memory check, the allocation check, QL's chunks. So a test on
// lavapipe runs as on the least roomy conformant device. Unset or 0: `info` as it is; any other value is refused.
DeviceInfo with_limits_profile(DeviceInfo info);

// Lists the physical devices the loader sees. Throws Error when no loader can be opened.
std::vector<DeviceInfo> enumerate_devices();

// Validation messages (warnings and errors) seen by every Context of this process; the tests require that
// none appears during a test.
std::uint64_t validation_message_count();

// Called with every validation message, after it is counted and printed, on the thread whose Vulkan call
// provoked it: the test main turns it into a test failure. `id` is the message's VUID (or the layer's name for
// it), `message` its text. Null: none.
using ValidationHook = void (*)(const char* id, const char* message);
void set_validation_hook(ValidationHook hook);

// A process's exit status: `status`, or 1 where it would be 0 but the validation layer reported a message, which
// it then names on stderr (so a CLI run under POPENGINE_VALIDATION=1 that misused Vulkan fails).
int exit_status_after_validation(int status);

// True when POPENGINE_VALIDATION is set to a non-zero value: the Khronos validation layer is then required.
bool validation_requested();

enum class MemoryUse {
    device,     // touched only by shaders: device-local
    upload,     // written by the host, read by shaders
    readback,   // written by shaders, read by the host
};

class Context;

class Buffer {
public:
    Buffer() = default;
    Buffer(Context& context, VkDeviceSize bytes, MemoryUse use);
    Buffer(Buffer&& other) noexcept;
    Buffer& operator=(Buffer&& other) noexcept;
    Buffer(const Buffer&) = delete;
    Buffer& operator=(const Buffer&) = delete;
    ~Buffer();

    VkBuffer handle() const { return buffer_; }
    VkDeviceSize size() const { return size_; }
    // The buffer's address for shaders (GL_EXT_buffer_reference).
    VkDeviceAddress device_address() const;
    // Host address of the contents where the memory is host-visible (always on lavapipe), else null.
    void* mapped() const { return mapped_; }
    // Where the mapped memory is not host-coherent: after the host writes it, flush() before the device reads;
    // after the device writes it, invalidate() before the host reads. Both do nothing on coherent memory.
    void flush() const;
    void invalidate() const;

private:
    void release();
    Context* context_ = nullptr;
    VkBuffer buffer_ = VK_NULL_HANDLE;
    VkDeviceMemory memory_ = VK_NULL_HANDLE;
    VkDeviceSize size_ = 0;
    void* mapped_ = nullptr;
    bool coherent_ = true;
    std::unique_ptr<NonCoherentShadow> shadow_;   // under the discrete-memory seam: what mapped_ shows
};

// A range of a buffer bound to one storage-buffer binding.
struct BufferRange {
    const Buffer* buffer = nullptr;
    VkDeviceSize offset = 0;
    VkDeviceSize bytes = VK_WHOLE_SIZE;
};

struct Shader {
    const char* name;
    std::span<const std::uint32_t> spirv;
    std::uint32_t storage_buffers;       // bindings 0..n-1, all storage buffers
    std::uint32_t push_constant_bytes;
};

struct Pipeline {
    const Shader* shader = nullptr;
    VkDescriptorSetLayout set_layout = VK_NULL_HANDLE;
    VkPipelineLayout layout = VK_NULL_HANDLE;
    VkPipeline pipeline = VK_NULL_HANDLE;
};

class Context {
public:
    struct Options {
        std::optional<std::uint32_t> device_index;   // else the best: discrete > integrated > virtual > CPU
        bool validation = validation_requested();
    };

    explicit Context(Options options);
    Context() : Context(Options{}) {}
    ~Context();
    Context(const Context&) = delete;
    Context& operator=(const Context&) = delete;

    const DeviceInfo& device_info() const { return info_; }
    const Functions& fn() const { return fn_; }
    VkDevice device() const { return device_; }
    VkQueue queue() const { return queue_; }
    VkCommandPool command_pool() const { return command_pool_; }
    bool validation_enabled() const { return validation_; }
    std::uint32_t memory_type_for(std::uint32_t allowed_types, MemoryUse use) const;
    // The properties a buffer of `use` in memory type `type` is treated as having: the type's own, less
    // host visibility (device use) and coherence (upload, readback) under the discrete-memory seam.
    VkMemoryPropertyFlags memory_flags_for(std::uint32_t type, MemoryUse use) const;
    // True under the test seam POPENGINE_VULKAN_DISCRETE_MEMORY=1, read when the Context is made.
    bool simulates_discrete_memory() const { return simulate_discrete_memory_; }
    // Device time of every Sequence run on this Context so far, from its timestamps (0 where
    // device_info().timestamps is false): the time some submission ran, submissions that overlapped (a breed's
    // two halves) counted once, except where the timestamps wrap (timestampValidBits < 64: each in whole). The
    // test seam POPENGINE_VULKAN_NO_TIMESTAMPS=1 makes a Context treat its queue as having no timestamps, as
    // some compute-only queue families have none.
    double device_seconds() const { return device_time_.seconds(); }

    // Built once per (shader, specialization constants) and kept for the Context's life, through the pipeline
    // cache on disk where there is one; the cache is written back when the Context is destroyed.
    const Pipeline& pipeline(const Shader& shader, const std::vector<std::uint32_t>& specialization);
    bool pipeline_cache_loaded() const { return pipeline_cache_ && pipeline_cache_->loaded(); }
    std::optional<std::filesystem::path> pipeline_cache_file() const { return vk::pipeline_cache_file(info_.pipeline_cache_key); }

    // Copies between host memory and a buffer; through a staging buffer where the buffer is not host-visible.
    void upload(Buffer& buffer, VkDeviceSize offset, const void* data, VkDeviceSize bytes);
    void download(const Buffer& buffer, VkDeviceSize offset, void* data, VkDeviceSize bytes);

private:
    void destroy();

    Functions fn_{};
    VkInstance instance_ = VK_NULL_HANDLE;
    VkDebugUtilsMessengerEXT messenger_ = VK_NULL_HANDLE;
    VkPhysicalDevice physical_ = VK_NULL_HANDLE;
    VkDevice device_ = VK_NULL_HANDLE;
    VkQueue queue_ = VK_NULL_HANDLE;
    std::uint32_t queue_family_ = 0;
    VkCommandPool command_pool_ = VK_NULL_HANDLE;
    VkPhysicalDeviceMemoryProperties memory_{};
    DeviceInfo info_;
    bool validation_ = false;
    bool simulate_discrete_memory_ = false;
    friend class Sequence;   // adds each run's device time
    void add_device_time(const std::array<std::uint64_t, 2>& stamps) {   // a run's start and end ticks
        device_time_.add(stamps, info_.timestamp_valid_bits, info_.timestamp_period_ns);
    }
    DeviceTime device_time_;
    std::map<std::pair<const Shader*, std::vector<std::uint32_t>>, Pipeline> pipelines_;
    std::unique_ptr<PipelineCache> pipeline_cache_;
};

// Dispatches and barriers recorded once into one command buffer, submitted as often as needed: run() submits and
// waits; submit() returns at once, so that the host works while the device runs, and wait() then waits for it.
class Sequence {
public:
    explicit Sequence(Context& context);
    ~Sequence();
    Sequence(const Sequence&) = delete;
    Sequence& operator=(const Sequence&) = delete;

    Sequence& dispatch(const Pipeline& pipeline, std::span<const BufferRange> bindings, const void* push_constants,
                       std::uint32_t groups_x);
    // The workgroup counts are read from `counts` at `offset` when the sequence runs, so the host can change
    // them between runs without recording again.
    Sequence& dispatch_indirect(const Pipeline& pipeline, std::span<const BufferRange> bindings,
                                const void* push_constants, const Buffer& counts, VkDeviceSize offset);
    // Makes every earlier shader or transfer write visible to every later shader or transfer.
    Sequence& barrier();
    Sequence& copy(const Buffer& source, VkDeviceSize source_offset, const Buffer& destination,
                   VkDeviceSize destination_offset, VkDeviceSize bytes);
    // Ends the recording on first use and submits it, without waiting; Error if the last submission was not waited for.
    void submit();
    // Waits for the submission; adds its device time to the Context's. A lost device or a timeout becomes an Error.
    void wait();
    bool pending() const { return pending_; }
    void run() {
        submit();
        wait();
    }
    // Device time of the last run(), from timestamps around the recording; nullopt where the device has none.
    std::optional<double> last_run_device_ns() const;

private:
    std::optional<std::array<std::uint64_t, 2>> last_run_stamps() const;
    void bind(const Pipeline& pipeline, std::span<const BufferRange> bindings, const void* push_constants);

    Context& context_;
    VkCommandBuffer commands_ = VK_NULL_HANDLE;
    VkQueryPool timestamps_ = VK_NULL_HANDLE;
    VkFence fence_ = VK_NULL_HANDLE;
    bool recording_ = true;
    bool pending_ = false;
    bool hung_ = false;   // its wait timed out: the device may still hold it
    bool ran_ = false;
};

}  // namespace pe::vk
