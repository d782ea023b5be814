// Fails the run when the Vulkan validation layer reported any message during a test. (A listener may not raise
// a failure itself, so it names the test and main's exit code carries the failure; ctest runs one test a process.)
#include <gtest/gtest.h>

#include <iostream>

#include "test_support.hpp"
#include "vulkan/context.hpp"

std::uint64_t pe::test::expected_validation_messages = 0;

namespace {

class ValidationListener : public testing::EmptyTestEventListener {
public:
    bool any_messages() const { return any_; }

private:
    void OnTestStart(const testing::TestInfo&) override {
        before_ = pe::vk::validation_message_count();
        pe::test::expected_validation_messages = 0;
    }
    void OnTestEnd(const testing::TestInfo& test) override {
        const std::uint64_t messages =
            pe::vk::validation_message_count() - before_ - pe::test::expected_validation_messages;
        if (messages == 0) return;
        any_ = true;
        std::cerr << "FAILED: " << test.test_suite_name() << "." << test.name() << " produced " << messages
                  << " Vulkan validation message(s)\n";
    }
    std::uint64_t before_ = 0;
    bool any_ = false;
};

}  // namespace

int main(int argc, char** argv) {
    testing::InitGoogleTest(&argc, argv);
    auto* listener = new ValidationListener;
    testing::UnitTest::GetInstance()->listeners().Append(listener);
    const int result = RUN_ALL_TESTS();
    return listener->any_messages() ? 1 : result;
}
