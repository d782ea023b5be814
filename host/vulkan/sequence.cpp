// Recording, submitting and waiting: the one place a submission's failures (a hung or lost device) surface.
#include <atomic>
#include <cstdlib>

#include "instance.hpp"

namespace pe::vk {
namespace {

// A dispatch on a real device takes milliseconds; on lavapipe the largest batches take seconds. A fence that
// has not signalled after this long means a hung or lost device.
const std::uint64_t kFenceTimeoutNs = 600ull * 1000 * 1000 * 1000;

// Test seam, for fault injection only: lavapipe cannot lose its device, so POPENGINE_INJECT_DEVICE_LOST_AFTER=N
// lets the first N submissions of the process finish and makes every later one report VK_ERROR_DEVICE_LOST from
// its fence wait, as a driver reports a lost device. The tests use it to show what a user sees on a lost device.
bool device_lost_injected() {
    const char* after = std::getenv("POPENGINE_INJECT_DEVICE_LOST_AFTER");
    if (!after || !*after) return false;
    static std::atomic<std::uint64_t> submissions{0};
    return ++submissions > std::strtoull(after, nullptr, 10);
}

}  // namespace

Sequence::Sequence(Context& context) : context_(context) {
    const Functions& fn = context.fn();
    VkCommandBufferAllocateInfo allocate{VK_STRUCTURE_TYPE_COMMAND_BUFFER_ALLOCATE_INFO};
    allocate.commandPool = context.command_pool();
    allocate.level = VK_COMMAND_BUFFER_LEVEL_PRIMARY;
    allocate.commandBufferCount = 1;
    check(fn.vkAllocateCommandBuffers(context.device(), &allocate, &commands_), "vkAllocateCommandBuffers");
    VkCommandBufferBeginInfo begin{VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO};
    check(fn.vkBeginCommandBuffer(commands_, &begin), "vkBeginCommandBuffer");
    VkFenceCreateInfo fence{VK_STRUCTURE_TYPE_FENCE_CREATE_INFO};
    check(fn.vkCreateFence(context.device(), &fence, nullptr, &fence_), "vkCreateFence");
    if (context.device_info().timestamps) {
        VkQueryPoolCreateInfo pool{VK_STRUCTURE_TYPE_QUERY_POOL_CREATE_INFO};
        pool.queryType = VK_QUERY_TYPE_TIMESTAMP;
        pool.queryCount = 2;
        check(fn.vkCreateQueryPool(context.device(), &pool, nullptr, &timestamps_), "vkCreateQueryPool");
        fn.vkCmdResetQueryPool(commands_, timestamps_, 0, 2);
        fn.vkCmdWriteTimestamp(commands_, VK_PIPELINE_STAGE_TOP_OF_PIPE_BIT, timestamps_, 0);
    }
}

Sequence::~Sequence() {
    const Functions& fn = context_.fn();
    // A command buffer is freed only once the device is done with it: a hung one is left to the device, and a
    // lost device's wait has nothing left to report.
    if (hung_) return;
    if (pending_) fn.vkWaitForFences(context_.device(), 1, &fence_, VK_TRUE, kFenceTimeoutNs);
    if (recording_) fn.vkEndCommandBuffer(commands_);
    fn.vkDestroyFence(context_.device(), fence_, nullptr);
    if (timestamps_) fn.vkDestroyQueryPool(context_.device(), timestamps_, nullptr);
    fn.vkFreeCommandBuffers(context_.device(), context_.command_pool(), 1, &commands_);
}

Sequence& Sequence::dispatch(const Pipeline& pipeline, std::span<const BufferRange> bindings,
                             const void* push_constants, std::uint32_t groups_x) {
    if (!recording_) throw Error("Vulkan: a Sequence cannot be extended after it has run");
    const std::uint32_t limit = context_.device_info().max_workgroup_count_x;
    if (groups_x == 0 || groups_x > limit) {
        throw Error(std::string("Vulkan: dispatch of ") + std::to_string(groups_x) + " workgroups of shader " +
                    pipeline.shader->name + " is outside 1.." + std::to_string(limit));
    }
    bind(pipeline, bindings, push_constants);
    context_.fn().vkCmdDispatch(commands_, groups_x, 1, 1);
    return *this;
}

Sequence& Sequence::dispatch_indirect(const Pipeline& pipeline, std::span<const BufferRange> bindings,
                                      const void* push_constants, const Buffer& counts, VkDeviceSize offset) {
    if (!recording_) throw Error("Vulkan: a Sequence cannot be extended after it has run");
    bind(pipeline, bindings, push_constants);
    context_.fn().vkCmdDispatchIndirect(commands_, counts.handle(), offset);
    return *this;
}

void Sequence::bind(const Pipeline& pipeline, std::span<const BufferRange> bindings, const void* push_constants) {
    if (bindings.size() != pipeline.shader->storage_buffers) {
        throw Error(std::string("Vulkan: shader ") + pipeline.shader->name + " takes " +
                    std::to_string(pipeline.shader->storage_buffers) + " buffers, " +
                    std::to_string(bindings.size()) + " given");
    }
    const Functions& fn = context_.fn();
    std::vector<VkDescriptorBufferInfo> infos(bindings.size());
    std::vector<VkWriteDescriptorSet> writes(bindings.size());
    for (std::uint32_t b = 0; b < bindings.size(); ++b) {
        infos[b] = {bindings[b].buffer->handle(), bindings[b].offset, bindings[b].bytes};
        writes[b] = {VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET};
        writes[b].dstBinding = b;
        writes[b].descriptorCount = 1;
        writes[b].descriptorType = VK_DESCRIPTOR_TYPE_STORAGE_BUFFER;
        writes[b].pBufferInfo = &infos[b];
    }
    fn.vkCmdBindPipeline(commands_, VK_PIPELINE_BIND_POINT_COMPUTE, pipeline.pipeline);
    fn.vkCmdPushDescriptorSetKHR(commands_, VK_PIPELINE_BIND_POINT_COMPUTE, pipeline.layout, 0,
                                 static_cast<std::uint32_t>(writes.size()), writes.data());
    if (pipeline.shader->push_constant_bytes) {
        fn.vkCmdPushConstants(commands_, pipeline.layout, VK_SHADER_STAGE_COMPUTE_BIT, 0,
                              pipeline.shader->push_constant_bytes, push_constants);
    }
}

Sequence& Sequence::barrier() {
    if (!recording_) throw Error("Vulkan: a Sequence cannot be extended after it has run");
    VkMemoryBarrier barrier{VK_STRUCTURE_TYPE_MEMORY_BARRIER};
    barrier.srcAccessMask = VK_ACCESS_SHADER_WRITE_BIT | VK_ACCESS_TRANSFER_WRITE_BIT;
    barrier.dstAccessMask = VK_ACCESS_SHADER_READ_BIT | VK_ACCESS_SHADER_WRITE_BIT | VK_ACCESS_TRANSFER_READ_BIT |
                            VK_ACCESS_TRANSFER_WRITE_BIT | VK_ACCESS_INDIRECT_COMMAND_READ_BIT;
    const VkPipelineStageFlags stages = VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT | VK_PIPELINE_STAGE_TRANSFER_BIT;
    context_.fn().vkCmdPipelineBarrier(commands_, stages, stages | VK_PIPELINE_STAGE_DRAW_INDIRECT_BIT, 0, 1, &barrier,
                                       0, nullptr, 0, nullptr);
    return *this;
}

Sequence& Sequence::copy(const Buffer& source, VkDeviceSize source_offset, const Buffer& destination,
                         VkDeviceSize destination_offset, VkDeviceSize bytes) {
    if (!recording_) throw Error("Vulkan: a Sequence cannot be extended after it has run");
    VkBufferCopy region{source_offset, destination_offset, bytes};
    context_.fn().vkCmdCopyBuffer(commands_, source.handle(), destination.handle(), 1, &region);
    return *this;
}

void Sequence::submit() {
    const Functions& fn = context_.fn();
    if (pending_ || hung_) throw Error("Vulkan: a Sequence was submitted again before its last submission finished");
    if (recording_) {
        // The host reads results after the fence: make every write of the recording visible to it.
        VkMemoryBarrier to_host{VK_STRUCTURE_TYPE_MEMORY_BARRIER};
        to_host.srcAccessMask = VK_ACCESS_SHADER_WRITE_BIT | VK_ACCESS_TRANSFER_WRITE_BIT;
        to_host.dstAccessMask = VK_ACCESS_HOST_READ_BIT;
        fn.vkCmdPipelineBarrier(commands_, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT | VK_PIPELINE_STAGE_TRANSFER_BIT,
                                VK_PIPELINE_STAGE_HOST_BIT, 0, 1, &to_host, 0, nullptr, 0, nullptr);
        if (timestamps_) fn.vkCmdWriteTimestamp(commands_, VK_PIPELINE_STAGE_BOTTOM_OF_PIPE_BIT, timestamps_, 1);
        check(fn.vkEndCommandBuffer(commands_), "vkEndCommandBuffer");
        recording_ = false;
    }
    VkSubmitInfo submit{VK_STRUCTURE_TYPE_SUBMIT_INFO};
    submit.commandBufferCount = 1;
    submit.pCommandBuffers = &commands_;
    check(fn.vkQueueSubmit(context_.queue(), 1, &submit, fence_), "vkQueueSubmit");
    pending_ = true;
}

void Sequence::wait() {
    if (!pending_) throw Error("Vulkan: wait() on a Sequence that was not submitted");
    const Functions& fn = context_.fn();
    const VkResult waited = fn.vkWaitForFences(context_.device(), 1, &fence_, VK_TRUE, kFenceTimeoutNs);
    if (waited == VK_TIMEOUT) {
        // The device may still use the command buffer: it is neither resubmitted nor freed (nor waited for again).
        hung_ = true;
        throw Error("Vulkan: the device did not finish a submission within 600 s (hung device)", VK_TIMEOUT);
    }
    pending_ = false;
    check(waited, "vkWaitForFences");
    check(fn.vkResetFences(context_.device(), 1, &fence_), "vkResetFences");
    // After the reset, so that the injected fault leaves every Vulkan object valid.
    if (device_lost_injected()) check(VK_ERROR_DEVICE_LOST, "vkWaitForFences");
    ran_ = true;
    // After the fence the results are available: reading them waits for nothing.
    if (const std::optional<std::array<std::uint64_t, 2>> stamps = last_run_stamps()) context_.add_device_time(*stamps);
}

std::optional<std::array<std::uint64_t, 2>> Sequence::last_run_stamps() const {
    if (!timestamps_ || !ran_) return std::nullopt;
    std::array<std::uint64_t, 2> stamps{};
    VkResult result = context_.fn().vkGetQueryPoolResults(context_.device(), timestamps_, 0, 2, sizeof(stamps),
                                                          stamps.data(), sizeof(std::uint64_t), VK_QUERY_RESULT_64_BIT);
    if (result != VK_SUCCESS) return std::nullopt;
    return stamps;
}

std::optional<double> Sequence::last_run_device_ns() const {
    const std::optional<std::array<std::uint64_t, 2>> stamps = last_run_stamps();
    if (!stamps) return std::nullopt;
    const DeviceInfo& info = context_.device_info();
    return static_cast<double>(elapsed_ticks(*stamps, info.timestamp_valid_bits)) * info.timestamp_period_ns;
}

}  // namespace pe::vk
