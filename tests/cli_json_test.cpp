// The JSON result files' numbers (cli/json.hpp): whatever float or double is written reads back as the same bits.
#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <limits>
#include <random>
#include <sstream>

#include "cli/json.hpp"

namespace {

TEST(CliJson, FloatsAndDoublesReadBackExactly) {
    std::mt19937_64 rng(13);
    std::vector<float> floats = {0.1f, 1.2f, 3.4028235e38f, 1.17549435e-38f, 1e-45f, -0.0f, 16.079319f};
    std::vector<double> doubles = {0.1 + 0.2, 1.0 / 3.0, 1e308, 5e-324, -2.5e-10};
    for (int i = 0; i < 2000; ++i) {
        floats.push_back(std::bit_cast<float>(std::uint32_t(rng()) & 0xff7fffffu));   // finite: exponent never all ones
        doubles.push_back(std::bit_cast<double>(rng() & 0xffefffffffffffffull));
    }
    pe::cli::Json json;
    json["floats"] = pe::cli::exact_floats(floats);
    json["doubles"] = doubles;
    std::ostringstream text;
    pe::cli::write_json(text, json);
    const pe::cli::Json read = pe::cli::Json::parse(text.str());
    for (std::size_t i = 0; i < floats.size(); ++i) {
        const float back = float(read["floats"][i].get<double>());
        EXPECT_EQ(std::bit_cast<std::uint32_t>(back), std::bit_cast<std::uint32_t>(floats[i])) << floats[i];
    }
    for (std::size_t i = 0; i < doubles.size(); ++i)
        EXPECT_EQ(std::bit_cast<std::uint64_t>(read["doubles"][i].get<double>()), std::bit_cast<std::uint64_t>(doubles[i]));
}

TEST(CliJson, AFloatIsWrittenAsItsShortestDecimal) {
    pe::cli::Json json = {{"cost", pe::cli::exact_float(1.2f)}, {"none", pe::cli::exact_float(std::nanf(""))}};
    std::ostringstream text;
    pe::cli::write_json(text, json);
    EXPECT_EQ(pe::cli::Json::parse(text.str()).dump(), R"({"cost":1.2,"none":null})");
}

}  // namespace
