// The viewer's keys are one table: the help overlay and `nmkit view --help` print it, and the README's
// viewer section names every key in it.
#include <algorithm>
#include <cctype>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

#include "app/viewer.h"
#include "support/run_tool.h"
#include "support/test_data.h"

namespace {

std::string lower(std::string s) {
    std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    return s;
}

// The keys a label names: "h, f1" -> h, f1; "1-9" -> 1, 9.
std::vector<std::string> keysOf(const std::string& label) {
    std::vector<std::string> keys;
    std::string key;
    for (const char c : label + ",") {
        if (c == ',' || (c == '-' && key.size() == 1)) {
            if (!key.empty()) keys.push_back(key);
            key.clear();
        } else if (c != ' ') {
            key += c;
        }
    }
    return keys;
}

}  // namespace

TEST(ViewerKeyTable, HelpAndViewHelpPrintTheTable) {
    const std::string help = nm::app::Viewer::keyHelp();
    const auto labels = nm::app::Viewer::keyLabels();
    ASSERT_GE(labels.size(), 17u);
    std::istringstream lines(help);
    std::size_t row = 0;
    for (std::string line; std::getline(lines, line) && row < labels.size();)
        if (line.rfind(labels[row], 0) == 0) ++row;  // in table order, each at the start of its line
    EXPECT_EQ(row, labels.size()) << help;
    const auto dir = nm::test::scratchDir();
    const auto run = nm::test::runNmkit("view --help", dir);
    ASSERT_EQ(run.status, 0);
    EXPECT_NE(run.stdoutText.find(help), std::string::npos) << run.stdoutText;
}

TEST(ViewerKeyTable, TheReadmeNamesEveryKey) {
    const std::string readme = lower(nm::test::readText(std::filesystem::path(NMKIT_TESTS_DIR).parent_path() / "README.md"));
    const std::size_t section = readme.find("\n## viewer");
    ASSERT_NE(section, std::string::npos);
    const std::string text = readme.substr(section, readme.find("\n## ", section + 1) - section);
    for (const std::string& label : nm::app::Viewer::keyLabels())
        for (const std::string& key : keysOf(lower(label)))
            EXPECT_NE(text.find("`" + key + "`"), std::string::npos)
                << "README's viewer section lacks `" << key << "` (" << label << ")";
}
