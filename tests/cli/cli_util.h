// Running the real orbitrace executable from tests: exit code, stdout and stderr.
#pragma once

#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "scratch.h"

namespace orbitrace::test {

struct ProcessResult {
    int exit_code = -1;
    std::string out;
    std::string err;
};

inline const std::string kSourceDir = ORBITRACE_SOURCE_DIR;

inline std::string quoted(const std::string& s) { return "'" + s + "'"; }

// Runs a shell command line, in `working_dir` if given.
inline ProcessResult run_command(const std::string& command, const std::filesystem::path& working_dir = {}) {
    static std::atomic<int> counter{0};
    const std::filesystem::path err_file = std::filesystem::temp_directory_path() /
        ("orbitrace_cli_test_" + std::to_string(::getpid()) + "_" + std::to_string(counter++) + ".err");
    const std::string cd = working_dir.empty() ? "" : "cd " + quoted(working_dir.string()) + " && ";
    const std::string cmd = cd + command + " 2>" + quoted(err_file.string()) + " </dev/null";
    ProcessResult r;
    FILE* pipe = ::popen(cmd.c_str(), "r");
    if (!pipe) return r;
    char buf[4096];
    size_t n;
    while ((n = std::fread(buf, 1, sizeof buf, pipe)) > 0) r.out.append(buf, n);
    const int status = ::pclose(pipe);
    r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    std::ifstream in(err_file);
    std::stringstream ss;
    ss << in.rdbuf();
    r.err = ss.str();
    std::filesystem::remove(err_file);
    return r;
}

// Runs `orbitrace <args>` (args already shell-quoted where needed), in `working_dir` if given.
inline ProcessResult run_orbitrace(const std::string& args, const std::filesystem::path& working_dir = {}) {
    return run_command(quoted(ORBITRACE_BINARY) + " " + args, working_dir);
}

inline ProcessResult run_orbitrace(const std::filesystem::path& working_dir, const std::string& args) {
    return run_orbitrace(args, working_dir);
}

// A fresh, empty folder for one test, removed when it passes.
inline std::filesystem::path fresh_dir(const std::string& name) { return scratch_dir(name); }

}  // namespace orbitrace::test
