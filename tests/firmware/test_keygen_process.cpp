// rigidlift-keygen as a real process (issue 15): a new key file of mode 0600
// even under umask 0, its fingerprint printed and the key itself never; an
// existing file left as it was, exit 2 with the reason.
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>

#include "firmware/config/team_key.hpp"

#include "test_data.hpp"

#include <CppUTest/TestHarness.h>

using namespace rigidlift::firmware;

namespace {

std::string slurp(const std::string& path) {
    std::ifstream in(path);
    std::ostringstream s;
    s << in.rdbuf();
    return s.str();
}

// Exit status of `rigidlift-keygen ARG` under `umask`, its stdout and stderr in `out`.
int keygen(const std::string& arg, const std::string& out, const char* umask = "022") {
    const std::string command = std::string("umask ") + umask + "; " +
                                rigidlift::test::testProgramCommand("rigidlift-keygen") + "'" +
                                arg + "' >'" + out + "' 2>&1";
    const int raw = std::system(command.c_str());
    return WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
}

}  // namespace

TEST_GROUP(KeygenProcess){};

TEST(KeygenProcess, WritesA0600KeyUnderUmaskZeroAndPrintsOnlyItsFingerprint) {
    char pattern[] = "/tmp/rigidlift-keygen-XXXXXX";
    const std::string dir = ::mkdtemp(pattern);
    const std::string key = dir + "/team.key", out = dir + "/out";
    LONGS_EQUAL(0, keygen(key, out, "000"));
    struct stat st {};
    CHECK(::stat(key.c_str(), &st) == 0);
    CHECK(S_ISREG(st.st_mode));
    LONGS_EQUAL(0600, st.st_mode & 07777);
    const link::TeamKey k = readTeamKeyFile(key);
    const std::string printed = slurp(out);
    STRCMP_EQUAL((key + ": new team key, fingerprint " + teamKeyFingerprint(k) + "\n").c_str(),
                 printed.c_str());
    // Not one hex pair run of the key's: the 64 digits never reach the output.
    const std::string line = slurp(key);
    const std::string digits = line.substr(line.find(' ') + 1, 64);
    CHECK(printed.find(digits.substr(0, 16)) == std::string::npos);

    // Again on the same path: refused, exit 2, the key unchanged.
    LONGS_EQUAL(2, keygen(key, out));
    const std::string refused = slurp(out);
    CHECK_TEXT(
        refused.find("rigidlift-keygen: " + key + ": already exists: refusing to overwrite") == 0,
        refused.c_str());
    STRCMP_EQUAL(line.c_str(), slurp(key).c_str());

    // Two runs draw two different keys.
    const std::string second = dir + "/second.key";
    LONGS_EQUAL(0, keygen(second, out));
    CHECK(readTeamKeyFile(second) != k);

    LONGS_EQUAL(2, keygen(dir + "/no-such-dir/team.key", out));
    CHECK(slurp(out).find("cannot be created: No such file or directory") != std::string::npos);
    std::remove(key.c_str());
    std::remove(second.c_str());
    std::remove(out.c_str());
    ::rmdir(dir.c_str());
}
