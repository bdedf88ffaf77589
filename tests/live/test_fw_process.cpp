// rigidlift-fw's bad input at boot: each a message naming where and why, and
// exit status 2, before anything starts.
#include <fstream>
#include <string>

#include "live_team.hpp"

#include <CppUTest/TestHarness.h>

using namespace rigidlift;

namespace {

struct Result {
    int status;
    std::string output;
};

Result runFw(const std::vector<std::string>& args, const char* tag, bool add_key = true) {
    const std::string log = "/tmp/rigidlift-fw-" + std::to_string(::getpid()) + "-" + tag + ".out";
    std::vector<std::string> argv{test::binary("rigidlift-fw")};
    argv.insert(argv.end(), args.begin(), args.end());
    // A valid team key unless the test names its own: these checks come after it.
    bool keyed = !add_key;
    for (const std::string& a : args) keyed |= a == "--key-file";
    if (!keyed) argv.insert(argv.end(), {"--key-file", test::sharedKeyFile()});
    test::Process p(argv, log);
    const int status = p.wait(10.0);
    Result r{status, p.output()};
    std::remove(log.c_str());
    return r;
}

void expectBadInput(const Result& r, const std::string& needle) {
    LONGS_EQUAL_TEXT(2, r.status, r.output.c_str());
    CHECK_TEXT(r.output.find(needle) != std::string::npos, r.output.c_str());
}

}  // namespace

TEST_GROUP(FwProcess){};

TEST(FwProcess, BadBootInputIsNamedAndExitsTwo) {
    const std::string board = test::source("board/qdrone-pair-tuned.toml");
    expectBadInput(
        runFw({"--board", board, "--vehicle", "7", "--hal", "host", "--world", "127.0.0.1:34000"},
              "id"),
        "no vehicle with id 7");
    expectBadInput(runFw({"--board", "/nonexistent.toml", "--vehicle", "1"}, "file"),
                   "/nonexistent.toml");
    expectBadInput(runFw({"--board", board, "--vehicle", "1", "--hal", "host"}, "world"),
                   "--hal host needs --world");
    expectBadInput(
        runFw({"--board", board, "--vehicle", "1", "--hal", "host", "--world", "localhost:1"},
              "name"),
        "the world server serves 127.0.0.1");
    expectBadInput(
        runFw({"--board", board, "--vehicle", "1", "--hal", "host", "--world", "127.0.0.1:65400"},
              "port"),
        "the port must be 1..64536");
    // --hal linux opens the team file's devices ([imu] device defaults to
    // /dev/spidev3.0); this machine has no spidev, and the message says which
    // device and why, nothing about drivers.
    {
        const Result r = runFw({"--board", board, "--vehicle", "1", "--hal", "linux"}, "linux");
        expectBadInput(r, "rigidlift-fw: /dev/spidev3.0: No such file or directory");
        CHECK_TEXT(r.output.find("driver") == std::string::npos, r.output.c_str());
    }
    const std::string id_file = "/tmp/rigidlift-fw-" + std::to_string(::getpid()) + ".id";
    std::ofstream(id_file) << "two\n";
    expectBadInput(runFw({"--board", board, "--vehicle-file", id_file, "--hal", "host", "--world",
                          "127.0.0.1:34000"},
                         "idfile"),
                   id_file + ": vehicle-id: must hold one integer");
    std::remove(id_file.c_str());
    // A team file without [network] cannot fly as processes.
    const std::string bare = "/tmp/rigidlift-fw-" + std::to_string(::getpid()) + ".toml";
    {
        std::string text = test::slurp(board);
        const auto from = text.find("[network]");
        const auto to = text.find("[[vehicle]]");
        text.erase(from, to - from);
        std::string::size_type at;
        while ((at = text.find("address = ")) != std::string::npos)
            text.erase(at, text.find('\n', at) - at + 1);
        std::ofstream(bare) << text;
    }
    expectBadInput(
        runFw({"--board", bare, "--vehicle", "1", "--hal", "host", "--world", "127.0.0.1:34000"},
              "nonet"),
        "no [network] table");
    std::remove(bare.c_str());
}

// The team key (issue 15): read right after the team file, refused with its
// path and reason before any device or link opens.
TEST(FwProcess, RefusesAMissingOrWorldReadableTeamKey) {
    const std::string board = test::source("board/qdrone-pair-tuned.toml");
    const std::vector<std::string> host{"--board", board,  "--vehicle", "1",
                                        "--hal",   "host", "--world",   "127.0.0.1:34000"};
    const auto with = [&](const std::vector<std::string>& more) {
        std::vector<std::string> a = host;
        a.insert(a.end(), more.begin(), more.end());
        return a;
    };
    char pattern[] = "/tmp/rigidlift-fw-key-XXXXXX";
    const std::string dir = ::mkdtemp(pattern);
    const std::string key = dir + "/team.key";
    CHECK(test::makeKeyFile(key));
    ::chmod(key.c_str(), 0644);
    expectBadInput(runFw(with({"--key-file", key}), "key644"),
                   "rigidlift-fw: " + key + ": mode 0644 lets every user read the team key");
    expectBadInput(runFw(with({"--key-file", dir + "/none.key"}), "nokey"),
                   dir +
                       "/none.key: no team key file: generate the team's key once with "
                       "`rigidlift-keygen PATH`");
    // Without --key-file: the team file's network.key_file, here the 0644 one.
    const std::string keyed_board = dir + "/team.toml";
    {
        std::string text = test::slurp(board);
        const auto at = text.find('\n', text.find("[network]"));
        CHECK(at != std::string::npos);
        text.insert(at + 1, "key_file = \"" + key + "\"\n");
        std::ofstream(keyed_board) << text;
    }
    std::vector<std::string> from_board = host;
    from_board[1] = keyed_board;
    expectBadInput(runFw(from_board, "keyboard", false), key + ": mode 0644 lets every user read");
    // Made private again, the same command line starts past the key (and
    // stops at the next check: no world server on that port is needed for it).
    ::chmod(key.c_str(), 0600);
    expectBadInput(runFw({"--board", keyed_board, "--vehicle", "7", "--hal", "host", "--world",
                          "127.0.0.1:34000"},
                         "keyok", false),
                   "no vehicle with id 7");
    std::remove(keyed_board.c_str());
    std::remove(key.c_str());
    ::rmdir(dir.c_str());
}
