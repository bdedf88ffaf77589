// The team key file (firmware/config/team_key.hpp, issue 15 "Keys"): real
// files in a private temporary directory, each refusal named with its path
// and reason. The fingerprint's expected value is Python's hashlib.blake2b
// (RFC 7693), not this code's output:
//   hashlib.blake2b(b"rigidlift team key fingerprint" + bytes(range(1, 33)),
//                   digest_size=32).hexdigest()[:16]
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cstdio>
#include <fstream>
#include <set>
#include <sstream>
#include <string>

#include "firmware/config/config_error.hpp"
#include "firmware/config/team_key.hpp"

#include <CppUTest/TestHarness.h>

using namespace rigidlift::firmware;

namespace {

const std::string kKeyHex = "0102030405060708090a0b0c0d0e0f101112131415161718191a1b1c1d1e1f20";

link::TeamKey counting() {
    link::TeamKey k{};
    for (std::size_t i = 0; i < k.size(); ++i) k[i] = static_cast<std::uint8_t>(i + 1);
    return k;
}

class TempDir {
  public:
    TempDir() {
        char pattern[] = "/tmp/rigidlift-key-XXXXXX";
        dir_ = ::mkdtemp(pattern);
    }
    ~TempDir() {
        for (const std::string& p : made_) {
            ::unlink(p.c_str());
            ::rmdir(p.c_str());
        }
        ::rmdir(dir_.c_str());
    }
    std::string path(const std::string& name) {
        made_.insert(dir_ + "/" + name);
        return dir_ + "/" + name;
    }
    // `text` in a new file of exactly `mode` (chmod: the umask does not apply).
    std::string file(const std::string& name, const std::string& text, mode_t mode) {
        const std::string p = path(name);
        std::ofstream(p) << text;
        ::chmod(p.c_str(), mode);
        return p;
    }

  private:
    std::string dir_;
    std::set<std::string> made_;
};

std::string errorOf(const std::string& path) {
    try {
        readTeamKeyFile(path);
    } catch (const ConfigError& e) {
        return e.what();
    }
    return "";
}

void expectRefused(const std::string& path, const std::string& reason) {
    const std::string e = errorOf(path);
    const std::string context = "message was: '" + e + "'";
    CHECK_TEXT(e.rfind(path + ": ", 0) == 0, context.c_str());
    CHECK_TEXT(e.find(reason) != std::string::npos, context.c_str());
}

mode_t modeOf(const std::string& path) {
    struct stat st {};
    CHECK(::stat(path.c_str(), &st) == 0);
    return st.st_mode & 07777;
}

std::string contents(const std::string& path) {
    std::ifstream in(path);
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
}

}  // namespace

TEST_GROUP(TeamKeyFile){};

TEST(TeamKeyFile, ReadsTheOneLineFormatAt0600And0640) {
    TempDir dir;
    const std::string line = "rigidlift-team-key-v1 " + kKeyHex + "\n";
    CHECK(readTeamKeyFile(dir.file("a.key", line, 0600)) == counting());
    CHECK(readTeamKeyFile(dir.file("b.key", line, 0400)) == counting());
    // Readable by the service's group, writable by nobody but the owner.
    CHECK(readTeamKeyFile(dir.file("c.key", line, 0640)) == counting());
    // Without its final newline (an editor that drops it): the same key.
    CHECK(readTeamKeyFile(dir.file("d.key", line.substr(0, line.size() - 1), 0600)) == counting());
}

TEST(TeamKeyFile, RefusesAWorldReadableOrWritableOrGroupWritableFile) {
    TempDir dir;
    const std::string line = "rigidlift-team-key-v1 " + kKeyHex + "\n";
    expectRefused(dir.file("a.key", line, 0644), "mode 0644 lets every user read the team key");
    expectRefused(dir.file("b.key", line, 0604), "mode 0604 lets every user read");
    expectRefused(dir.file("c.key", line, 0602), "mode 0602 lets every user write the team key");
    expectRefused(dir.file("d.key", line, 0620), "mode 0620 lets the file's group replace");
}

TEST(TeamKeyFile, RefusesAMissingFileADirectoryAndASymlink) {
    TempDir dir;
    expectRefused(dir.path("none.key"),
                  "no team key file: generate the team's key once with "
                  "`rigidlift-keygen PATH`");
    const std::string sub = dir.path("sub.key");
    CHECK(::mkdir(sub.c_str(), 0700) == 0);
    expectRefused(sub, "is not a regular file (a directory)");
    const std::string target =
        dir.file("target.key", "rigidlift-team-key-v1 " + kKeyHex + "\n", 0600);
    const std::string link = dir.path("link.key");
    CHECK(::symlink(target.c_str(), link.c_str()) == 0);
    expectRefused(link, "is a symbolic link");
    const std::string fifo = dir.path("fifo.key");
    CHECK(::mkfifo(fifo.c_str(), 0600) == 0);
    expectRefused(fifo, "is not a regular file (a device, FIFO or socket)");
}

TEST(TeamKeyFile, RefusesEveryOtherText) {
    TempDir dir;
    const std::string tag = "rigidlift-team-key-v1 ";
    expectRefused(dir.file("empty.key", "", 0600), "is empty: expected one line");
    expectRefused(dir.file("raw.key", kKeyHex + "\n", 0600),
                  "does not start with \"rigidlift-team-key-v1 \"");
    expectRefused(dir.file("v2.key", "rigidlift-team-key-v2 " + kKeyHex + "\n", 0600),
                  "does not start with");
    // 31 bytes: one byte short.
    expectRefused(dir.file("short.key", tag + kKeyHex.substr(0, 62) + "\n", 0600),
                  "the key has 62 characters, not 64 (a 32-byte key)");
    expectRefused(dir.file("long.key", tag + kKeyHex + "00\n", 0600), "has 66 characters");
    expectRefused(dir.file("two.key", tag + kKeyHex + "\n\n", 0600), "has 65 characters");
    std::string upper = kKeyHex;
    upper[20] = 'A';
    expectRefused(dir.file("upper.key", tag + upper + "\n", 0600),
                  "character 43 of the line is not a lowercase hex digit");
    std::string bad = kKeyHex;
    bad[0] = 'g';
    expectRefused(dir.file("bad.key", tag + bad + "\n", 0600),
                  "character 23 of the line is not a lowercase hex digit");
    expectRefused(dir.file("dos.key", tag + kKeyHex + "\r\n", 0600), "has a carriage return");
    expectRefused(dir.file("big.key", tag + std::string(1000, 'a') + "\n", 0600),
                  "is longer than 256 bytes");
    expectRefused(dir.file("zero.key", tag + std::string(64, '0') + "\n", 0600),
                  "the key is all zeros");
}

TEST(TeamKeyFile, WritesTheFormatAt0600UnderUmaskZeroAndReadsItBack) {
    TempDir dir;
    const mode_t old = ::umask(0);
    const std::string p = dir.path("new.key");
    writeNewTeamKeyFile(p, counting());
    ::umask(old);
    LONGS_EQUAL(0600, modeOf(p));
    STRCMP_EQUAL(("rigidlift-team-key-v1 " + kKeyHex + "\n").c_str(), contents(p).c_str());
    CHECK(readTeamKeyFile(p) == counting());
}

TEST(TeamKeyFile, NeverOverwritesNorWritesThroughALink) {
    TempDir dir;
    const std::string existing = dir.file("old.key", "not a key\n", 0600);
    try {
        writeNewTeamKeyFile(existing, counting());
        FAIL("an existing file was overwritten");
    } catch (const ConfigError& e) {
        const std::string m = e.what();
        CHECK_TEXT(m.find(existing + ": already exists: refusing to overwrite") == 0, m.c_str());
    }
    STRCMP_EQUAL("not a key\n", contents(existing).c_str());
    // A dangling link: O_EXCL refuses it too, so nothing appears at its target.
    const std::string target = dir.path("elsewhere.key");
    const std::string link = dir.path("link.key");
    CHECK(::symlink(target.c_str(), link.c_str()) == 0);
    CHECK_THROWS(ConfigError, writeNewTeamKeyFile(link, counting()));
    CHECK(::access(target.c_str(), F_OK) != 0);
    CHECK_THROWS(ConfigError, writeNewTeamKeyFile(dir.path("zero.key"), link::TeamKey{}));
}

TEST(TeamKeyFile, AnUnwritableDirectoryIsNamed) {
    try {
        writeNewTeamKeyFile("/nonexistent-rigidlift-dir/team.key", counting());
        FAIL("no error");
    } catch (const ConfigError& e) {
        const std::string m = e.what();
        CHECK_TEXT(m.find("/nonexistent-rigidlift-dir/team.key: cannot be created: ") == 0,
                   m.c_str());
    }
}

TEST_GROUP(TeamKeyRandom){};

TEST(TeamKeyRandom, KeysAndSessionsDifferAndAreNeverZero) {
    // 2^-256 and 2^-64 chances of a collision: a repeat means no randomness.
    const link::TeamKey a = randomTeamKey(), b = randomTeamKey();
    CHECK(a != b);
    CHECK(a != link::TeamKey{});
    std::set<std::uint64_t> sessions;
    for (int i = 0; i < 100; ++i) {
        const std::uint64_t s = randomSessionNonce();
        CHECK(s != 0);
        sessions.insert(s);
    }
    LONGS_EQUAL(100, sessions.size());
}

TEST(TeamKeyRandom, FingerprintIsBlake2bOfThePrefixAndKey) {
    STRCMP_EQUAL("760480723a40432d", teamKeyFingerprint(counting()).c_str());
    link::TeamKey other = counting();
    other[31] ^= 1;
    CHECK(teamKeyFingerprint(other) != teamKeyFingerprint(counting()));
}
