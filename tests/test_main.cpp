// Every Vulkan validation message fails the test that provoked it, with the message's text in gtest's own report,
// unless the test expects exactly that VUID (pe::test::ExpectValidationMessage).
#include <gtest/gtest.h>

#include "test_support.hpp"
#include "vulkan/context.hpp"

namespace {

void fail_on_validation_message(const char* id, const char* message) {
    if (pe::test::ExpectValidationMessage::accept(id)) return;
    ADD_FAILURE() << "Vulkan validation message " << id << ": " << message;
}

}  // namespace

int main(int argc, char** argv) {
    testing::InitGoogleTest(&argc, argv);
    pe::vk::set_validation_hook(fail_on_validation_message);
    return RUN_ALL_TESTS();
}
