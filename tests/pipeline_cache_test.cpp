// The pipeline cache on disk: written when a Context that built pipelines ends, found by the next, and never
// trusted where its header does not name this device (a corrupt file, another device's or driver's).
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>

#include "backends/shaders.hpp"
#include "vulkan/context.hpp"

namespace {

namespace fs = std::filesystem;

std::vector<std::uint8_t> read_bytes(const fs::path& file) {
    std::ifstream in(file, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void write_bytes(const fs::path& file, const std::vector<std::uint8_t>& bytes) {
    std::ofstream out(file, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(bytes.data()), std::streamsize(bytes.size()));
}

// Each test in a cache folder of its own (XDG_CACHE_HOME), left as it found the environment.
class PipelineCacheFile : public testing::Test {
protected:
    void SetUp() override {
        folder_ = fs::temp_directory_path() /
                  ("popengine_cache_" + std::string(testing::UnitTest::GetInstance()->current_test_info()->name()));
        fs::remove_all(folder_);
        setenv("XDG_CACHE_HOME", folder_.c_str(), 1);
        unsetenv("POPENGINE_PIPELINE_CACHE");
    }
    void TearDown() override {
        unsetenv("XDG_CACHE_HOME");
        unsetenv("POPENGINE_PIPELINE_CACHE");
        fs::remove_all(folder_);
    }

    // Builds one pipeline in a Context of its own and returns whether that Context found a usable cache file.
    static bool build_a_pipeline() {
        pe::vk::Context context;
        const bool loaded = context.pipeline_cache_loaded();
        context.pipeline(pe::shaders::philox_fill, {});
        return loaded;
    }

    static fs::path cache_file() { return *pe::vk::Context().pipeline_cache_file(); }

    fs::path folder_;
};

TEST_F(PipelineCacheFile, IsWrittenUnderTheCacheFolderAndFoundByTheNextRun) {
    EXPECT_EQ(cache_file().parent_path(), folder_ / "popengine");
    EXPECT_FALSE(build_a_pipeline());
    ASSERT_TRUE(fs::exists(cache_file()));
    const pe::vk::DeviceInfo device = pe::vk::Context().device_info();
    EXPECT_TRUE(pe::vk::pipeline_cache_data_fits(read_bytes(cache_file()), device.pipeline_cache_key));
    EXPECT_TRUE(build_a_pipeline());
}

TEST_F(PipelineCacheFile, ACorruptFileIsIgnoredAndRewritten) {
    fs::create_directories(cache_file().parent_path());
    write_bytes(cache_file(), std::vector<std::uint8_t>(100, 0xA5));
    EXPECT_FALSE(build_a_pipeline());
    EXPECT_TRUE(build_a_pipeline());
}

// Another device's file, otherwise whole: its vendor ID (bytes 8..11 of VkPipelineCacheHeaderVersionOne) changed.
TEST_F(PipelineCacheFile, AForeignHeaderIsIgnoredAndRewritten) {
    build_a_pipeline();
    std::vector<std::uint8_t> foreign = read_bytes(cache_file());
    ASSERT_GE(foreign.size(), 32u);
    foreign[8] ^= 0xFF;
    write_bytes(cache_file(), foreign);
    const pe::vk::PipelineCacheKey key = pe::vk::Context().device_info().pipeline_cache_key;
    EXPECT_FALSE(pe::vk::pipeline_cache_data_fits(foreign, key));
    EXPECT_FALSE(build_a_pipeline());
    EXPECT_TRUE(pe::vk::pipeline_cache_data_fits(read_bytes(cache_file()), key));
}

TEST_F(PipelineCacheFile, OffWritesNothing) {
    setenv("POPENGINE_PIPELINE_CACHE", "off", 1);
    EXPECT_FALSE(pe::vk::Context().pipeline_cache_file().has_value());
    EXPECT_FALSE(build_a_pipeline());
    EXPECT_FALSE(fs::exists(folder_ / "popengine"));   // (the driver may keep a cache of its own beside it)
}

TEST(PipelineCacheKey, TruncatedDataNeverFits) {
    const pe::vk::PipelineCacheKey key = pe::vk::Context().device_info().pipeline_cache_key;
    EXPECT_FALSE(pe::vk::pipeline_cache_data_fits({}, key));
    EXPECT_FALSE(pe::vk::pipeline_cache_data_fits(std::vector<std::uint8_t>(31, 0), key));
}

}  // namespace
