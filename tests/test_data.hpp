// Where the unit tests find the files they read (team files, scenarios,
// PROTOCOL.md, README.md) and the programs they run (rigidlift-inspect,
// rigidlift-gcs).
//
// Host builds (dev, release): the source tree and the build's bin/, whose
// paths are compiled in (RIGIDLIFT_SOURCE_DIR, RIGIDLIFT_BIN_DIR): edit a team
// file, rerun, no copy step.
//
// Board builds (RIGIDLIFT_TEST_DATA_RELOCATABLE, the aero and aarch64
// presets): the executables run on a board without this tree, so they embed
// no path of this machine and resolve everything from their own location
// (/proc/self/exe, which qemu-user also reports as the guest program), in the
// build tree (<build>/bin/X_tests) and installed (/usr/libexec/rigidlift-tests/X_tests):
//   data      <exe_dir>/../share/rigidlift/tests/RELATIVE     (build: <build>/share/...,
//                                                              staged by tests/board_tests.cmake)
//             else <exe_dir>/../../share/rigidlift/tests/RELATIVE   (installed: /usr/share/...)
//   programs  <exe_dir>/NAME (build: <build>/bin), else <exe_dir>/../../bin/NAME
//             (installed: /usr/bin, from the rigidlift package).
// RIGIDLIFT_TEST_EMULATOR (environment, words separated by spaces): the
// command a child program runs under. ctest sets it to the cross build's
// qemu-aarch64 (this machine has no binfmt_misc, so an aarch64 test under qemu
// cannot exec an aarch64 child directly); unset on a board.
#pragma once

#include <unistd.h>

#include <climits>
#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <string>
#include <vector>

namespace rigidlift::test {

#if RIGIDLIFT_TEST_DATA_RELOCATABLE
// The directory of this test executable, without the trailing slash.
inline std::string executableDir() {
    char buf[PATH_MAX];
    const ssize_t n = ::readlink("/proc/self/exe", buf, sizeof buf - 1);
    if (n <= 0) return ".";
    std::string path(buf, static_cast<std::size_t>(n));
    const std::size_t slash = path.rfind('/');
    return slash == std::string::npos ? std::string(".") : path.substr(0, slash);
}
#endif

// RELATIVE as in the source tree: "board/qdrone-pair.toml", "firmware/PROTOCOL.md".
inline std::string testDataPath(const std::string& relative) {
#if RIGIDLIFT_TEST_DATA_RELOCATABLE
    const std::string dir = executableDir();
    const std::string build_tree = dir + "/../share/rigidlift/tests";
    const std::string root =
        ::access(build_tree.c_str(), F_OK) == 0 ? build_tree : dir + "/../../share/rigidlift/tests";
    return root + "/" + relative;
#else
    return std::string(RIGIDLIFT_SOURCE_DIR) + "/" + relative;
#endif
}

// One of the project's programs, e.g. "rigidlift-inspect".
inline std::string testBinaryPath(const std::string& name) {
#if RIGIDLIFT_TEST_DATA_RELOCATABLE
    const std::string dir = executableDir();
    const std::string beside = dir + "/" + name;
    if (::access(beside.c_str(), X_OK) == 0) return beside;
    return dir + "/../../bin/" + name;
#else
    return std::string(RIGIDLIFT_BIN_DIR) + "/" + name;
#endif
}

// The words to exec before a program's own: RIGIDLIFT_TEST_EMULATOR's.
inline std::vector<std::string> testEmulatorWords() {
    std::vector<std::string> words;
    const char* emulator = std::getenv("RIGIDLIFT_TEST_EMULATOR");
    if (emulator == nullptr) return words;
    std::istringstream in(emulator);
    for (std::string w; in >> w;) words.push_back(w);
    return words;
}

// argv for execv/execvp: the emulator's words (if any), then the program.
inline std::vector<std::string> testProgramArgv(const std::string& name) {
    std::vector<std::string> argv = testEmulatorWords();
    argv.push_back(testBinaryPath(name));
    return argv;
}

// The program as the start of a /bin/sh command line (paths single-quoted).
inline std::string testProgramCommand(const std::string& name) {
    std::string command;
    for (const std::string& w : testProgramArgv(name)) command += "'" + w + "' ";
    return command;
}

// True, with a line on stderr, when this test runs under RIGIDLIFT_TEST_EMULATOR
// and needs what the emulator does not provide (`lacks` says what): qemu-user
// 7.2 has no SO_RXQ_OVFL socket option, answers an ioctl it does not know with
// ENOSYS instead of the kernel's ENOTTY, and refuses the serial speeds above
// 460800. On a board (no emulator) always false: the test runs there, by run-tests.
inline bool skippedUnderEmulator(const char* lacks) {
    const char* emulator = std::getenv("RIGIDLIFT_TEST_EMULATOR");
    if (emulator == nullptr) return false;
    std::fprintf(stderr, "\n  skipped under %s, which lacks %s (runs on the board)\n", emulator,
                 lacks);
    return true;
}

}  // namespace rigidlift::test
