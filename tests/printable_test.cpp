// Issue 27, 5: inspect and the error messages printed a joint name's escape sequences and a binary file's bytes
// to the terminal as they were. pe::printable (host/printable.hpp) writes them as \xNN.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <string>

#include "printable.hpp"
#include "test_support.hpp"

namespace {

namespace fs = std::filesystem;

TEST(Printable, ControlCharactersAndBytesThatAreNoUtf8AreEscaped) {
    EXPECT_EQ(pe::printable("Hips"), "Hips");
    EXPECT_EQ(pe::printable("a\tb\nc"), "a\tb\nc");                  // layout, not control
    EXPECT_EQ(pe::printable("\x1b]0;title\x07"), "\\x1b]0;title\\x07");
    EXPECT_EQ(pe::printable(std::string("n\0ul\x7f", 5)), "n\\x00ul\\x7f");
    EXPECT_EQ(pe::printable("H\xc3\xbc" "fte"), "H\xc3\xbc" "fte");       // UTF-8 ("Hüfte") stays
    EXPECT_EQ(pe::printable("\xc2\x9b" "2J"), "\\xc2\\x9b2J");            // C1 CSI, encoded as UTF-8
    EXPECT_EQ(pe::printable("\xff\xfe\xc3"), "\\xff\\xfe\\xc3");          // no UTF-8; a sequence cut short
}

bool has_control_bytes(const std::string& text) {
    return std::any_of(text.begin(), text.end(), [](char c) { return (c >= 0 && c < 0x20 && c != '\n' && c != '\t') || c == 0x7f; });
}

TEST(Printable, InspectEscapesAJointNameAndAnErrorQuotingAFile) {
    pe::test::TemporaryFolder folder("printable_inspect");
    std::string walk = pe::test::read_file(fs::path(POPENGINE_DATA_DIR) / "cmu_07_01_walk.bvh");
    const std::string joint = "JOINT LeftFingerBase";
    walk.replace(walk.find(joint), joint.size(), "JOINT Left\x1b[2J\x1b]0;pwned\x07" "Finger");
    pe::test::write_file(folder.path() / "named.bvh", walk);
    const auto shown = pe::test::run_cli("inspect " + (folder.path() / "named.bvh").string());
    EXPECT_EQ(shown.exit_code, 0) << shown.output;
    EXPECT_NE(shown.output.find("Left\\x1b[2J\\x1b]0;pwned\\x07Finger"), std::string::npos) << shown.output;
    EXPECT_FALSE(has_control_bytes(shown.output));

    pe::test::write_file(folder.path() / "binary.bvh", "HIERARCHY\nROOT a\n{\nOFFSET 0 0 \x1b[2J\x01\x02\n");
    const auto refused = pe::test::run_cli("inspect " + (folder.path() / "binary.bvh").string());
    EXPECT_EQ(refused.exit_code, 2) << refused.output;
    EXPECT_NE(refused.output.find("\\x1b[2J\\x01\\x02"), std::string::npos) << refused.output;
    EXPECT_FALSE(has_control_bytes(refused.output));
}

}  // namespace
