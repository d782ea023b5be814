// Device memory of the type a buffer's use needs, and copies to and from it: in place where the host sees the
// memory, else through a staging buffer.
#include <cstring>
#include <utility>

#include "instance.hpp"

namespace pe::vk {

Buffer::Buffer(Context& context, VkDeviceSize bytes, MemoryUse use) : context_(&context), size_(bytes) {
    const Functions& fn = context.fn();
    const DeviceInfo& info = context.device_info();
    if (bytes == 0) throw Error("Vulkan: a buffer of 0 bytes was requested");
    if (bytes > info.max_allocation_bytes) {
        throw Error("Vulkan: a buffer of " + std::to_string(bytes) + " bytes exceeds the device's largest allocation (" +
                    std::to_string(info.max_allocation_bytes) + " bytes)", VK_ERROR_OUT_OF_DEVICE_MEMORY);
    }
    VkBufferCreateInfo buffer_info{VK_STRUCTURE_TYPE_BUFFER_CREATE_INFO};
    buffer_info.size = bytes;
    buffer_info.usage = VK_BUFFER_USAGE_STORAGE_BUFFER_BIT | VK_BUFFER_USAGE_TRANSFER_SRC_BIT |
                        VK_BUFFER_USAGE_TRANSFER_DST_BIT | VK_BUFFER_USAGE_INDIRECT_BUFFER_BIT |
                        VK_BUFFER_USAGE_SHADER_DEVICE_ADDRESS_BIT;
    buffer_info.sharingMode = VK_SHARING_MODE_EXCLUSIVE;
    check(fn.vkCreateBuffer(context.device(), &buffer_info, nullptr, &buffer_), "vkCreateBuffer");
    try {
        VkMemoryRequirements requirements{};
        fn.vkGetBufferMemoryRequirements(context.device(), buffer_, &requirements);
        VkMemoryAllocateFlagsInfo flags_info{VK_STRUCTURE_TYPE_MEMORY_ALLOCATE_FLAGS_INFO};
        flags_info.flags = VK_MEMORY_ALLOCATE_DEVICE_ADDRESS_BIT;
        VkMemoryAllocateInfo allocate{VK_STRUCTURE_TYPE_MEMORY_ALLOCATE_INFO};
        allocate.pNext = &flags_info;
        allocate.allocationSize = requirements.size;
        allocate.memoryTypeIndex = context.memory_type_for(requirements.memoryTypeBits, use);
        VkResult result = fn.vkAllocateMemory(context.device(), &allocate, nullptr, &memory_);
        if (result != VK_SUCCESS) {
            throw Error("Vulkan: allocating " + std::to_string(requirements.size) + " bytes of device memory failed: " +
                        result_name(result), result);
        }
        check(fn.vkBindBufferMemory(context.device(), buffer_, memory_, 0), "vkBindBufferMemory");
        const VkMemoryPropertyFlags flags = context.memory_flags_for(allocate.memoryTypeIndex, use);
        if (flags & VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT) {
            check(fn.vkMapMemory(context.device(), memory_, 0, VK_WHOLE_SIZE, 0, &mapped_), "vkMapMemory");
            coherent_ = (flags & VK_MEMORY_PROPERTY_HOST_COHERENT_BIT) != 0;
            if (context.simulates_discrete_memory()) shadow_ = std::make_unique<NonCoherentShadow>(mapped_, bytes);
            if (shadow_) mapped_ = shadow_->host();
        }
    } catch (...) {
        release();
        throw;
    }
}

VkDeviceAddress Buffer::device_address() const {
    const VkBufferDeviceAddressInfo info{VK_STRUCTURE_TYPE_BUFFER_DEVICE_ADDRESS_INFO, nullptr, buffer_};
    return context_->fn().vkGetBufferDeviceAddress(context_->device(), &info);
}

// The whole allocation: VK_WHOLE_SIZE from 0 needs no rounding to nonCoherentAtomSize.
void Buffer::flush() const {
    if (!mapped_ || coherent_) return;
    if (shadow_) shadow_->flush();
    const VkMappedMemoryRange range{VK_STRUCTURE_TYPE_MAPPED_MEMORY_RANGE, nullptr, memory_, 0, VK_WHOLE_SIZE};
    check(context_->fn().vkFlushMappedMemoryRanges(context_->device(), 1, &range), "vkFlushMappedMemoryRanges");
}

void Buffer::invalidate() const {
    if (!mapped_ || coherent_) return;
    const VkMappedMemoryRange range{VK_STRUCTURE_TYPE_MAPPED_MEMORY_RANGE, nullptr, memory_, 0, VK_WHOLE_SIZE};
    check(context_->fn().vkInvalidateMappedMemoryRanges(context_->device(), 1, &range),
          "vkInvalidateMappedMemoryRanges");
    if (shadow_) shadow_->invalidate();
}

Buffer::Buffer(Buffer&& other) noexcept { *this = std::move(other); }

Buffer& Buffer::operator=(Buffer&& other) noexcept {
    if (this != &other) {
        release();
        context_ = std::exchange(other.context_, nullptr);
        buffer_ = std::exchange(other.buffer_, VK_NULL_HANDLE);
        memory_ = std::exchange(other.memory_, VK_NULL_HANDLE);
        size_ = std::exchange(other.size_, 0);
        mapped_ = std::exchange(other.mapped_, nullptr);
        coherent_ = std::exchange(other.coherent_, true);
        shadow_ = std::move(other.shadow_);
    }
    return *this;
}

Buffer::~Buffer() { release(); }

void Buffer::release() {
    if (!context_) return;
    const Functions& fn = context_->fn();
    if (buffer_) fn.vkDestroyBuffer(context_->device(), buffer_, nullptr);
    if (memory_) fn.vkFreeMemory(context_->device(), memory_, nullptr);
    buffer_ = VK_NULL_HANDLE;
    memory_ = VK_NULL_HANDLE;
    mapped_ = nullptr;
    shadow_.reset();
    context_ = nullptr;
}

void Context::upload(Buffer& buffer, VkDeviceSize offset, const void* data, VkDeviceSize bytes) {
    if (bytes == 0) return;
    if (buffer.mapped()) {
        std::memcpy(static_cast<char*>(buffer.mapped()) + offset, data, bytes);
        buffer.flush();
        return;
    }
    Buffer staging(*this, bytes, MemoryUse::upload);
    std::memcpy(staging.mapped(), data, bytes);
    staging.flush();
    Sequence copy(*this);
    copy.copy(staging, 0, buffer, offset, bytes).run();
}

void Context::download(const Buffer& buffer, VkDeviceSize offset, void* data, VkDeviceSize bytes) {
    if (bytes == 0) return;
    if (buffer.mapped()) {
        buffer.invalidate();
        std::memcpy(data, static_cast<const char*>(buffer.mapped()) + offset, bytes);
        return;
    }
    Buffer staging(*this, bytes, MemoryUse::readback);
    Sequence copy(*this);
    copy.copy(buffer, offset, staging, 0, bytes).run();
    staging.invalidate();
    std::memcpy(data, staging.mapped(), bytes);
}

}  // namespace pe::vk
