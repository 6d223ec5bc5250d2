// Folders the tests write into: made fresh under the system temp folder and removed when the
// test that made them passes. A failing test's folder stays, so its files can be looked at (the
// log names it). Without this every run of the suite left ~30 folders behind in /tmp.
#pragma once

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

namespace orbitrace::test {

class ScratchCleaner : public ::testing::EmptyTestEventListener {
public:
    // Folders made outside any test (a suite's set-up) are removed at the end of the program.
    void add(const std::filesystem::path& dir, bool in_test) { (in_test ? m_test : m_program).push_back(dir); }

    void OnTestEnd(const ::testing::TestInfo& info) override { clean(m_test, info.result()->Passed()); }
    void OnTestProgramEnd(const ::testing::UnitTest& unit) override { clean(m_program, unit.Passed()); }

private:
    static void clean(std::vector<std::filesystem::path>& dirs, bool passed) {
        for (const auto& d : dirs) {
            std::error_code ignored;
            if (passed) {
                std::filesystem::permissions(d, std::filesystem::perms::owner_all, ignored);
                std::filesystem::remove_all(d, ignored);
            } else if (std::filesystem::exists(d, ignored)) {
                std::fprintf(stderr, "kept for inspection: %s\n", d.c_str());
            }
        }
        dirs.clear();
    }
    std::vector<std::filesystem::path> m_test, m_program;
};

inline ScratchCleaner& scratch_cleaner() {
    static ScratchCleaner* cleaner = [] {
        auto* c = new ScratchCleaner;  // owned by googletest's listener list from here on
        ::testing::UnitTest::GetInstance()->listeners().Append(c);
        return c;
    }();
    return *cleaner;
}

// A fresh, empty folder `orbitrace_<name>_<pid>`, removed once the current test passes, or with
// `whole_program`, once every test has (for a folder several tests share).
inline std::filesystem::path scratch_dir(const std::string& name, bool whole_program = false) {
    const auto d = std::filesystem::temp_directory_path() / ("orbitrace_" + name + "_" + std::to_string(::getpid()));
    std::filesystem::remove_all(d);
    std::filesystem::create_directories(d);
    scratch_cleaner().add(d, !whole_program && ::testing::UnitTest::GetInstance()->current_test_info() != nullptr);
    return d;
}

// A scratch_dir of its own for each object, named after the running test and a counter, under
// the same policy: removed once the test passes, kept for inspection when it fails.
class ScratchDir {
public:
    ScratchDir() {
        static std::atomic<int> counter{0};
        const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
        std::string test = info ? std::string(info->test_suite_name()) + "." + info->name() : std::string("test");
        std::replace(test.begin(), test.end(), '/', '_');  // parameterised tests: Suite/Name.Test/0
        m_path = scratch_dir(test + "_" + std::to_string(counter++));
    }
    ScratchDir(const ScratchDir&) = delete;
    ScratchDir& operator=(const ScratchDir&) = delete;
    const std::filesystem::path& path() const { return m_path; }
    std::filesystem::path operator/(const std::string& name) const { return m_path / name; }

private:
    std::filesystem::path m_path;
};

}  // namespace orbitrace::test
