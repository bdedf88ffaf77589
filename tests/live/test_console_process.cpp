// The console of a real rigidlift-fw process through a real pseudo-terminal
// (issue 13), opened the way picocom does (raw mode on the slave): set, read
// back and save a gain; restart and find it; garbage, an over-long line and a
// 1 MB flood answered ERR or dropped with the process alive and no parameter
// changed; a torn overlay ignored at boot with its message. The firmware
// runs --hal host against a world port nobody serves: the leader stays
// disarmed (no IMU, no motion capture), which the console does not need.
#include <unistd.h>

#include <cstdlib>
#include <fstream>
#include <random>
#include <string>

#include "firmware/config/board_config.hpp"
#include "firmware/config/parameters.hpp"
#include "live_team.hpp"
#include "pty_terminal.hpp"

#include <CppUTest/TestHarness.h>

using namespace rigidlift;

namespace {

using test::kPrompt;
using test::Terminal;

struct Firmware {
    test::Process process;
    std::string pty;
};

Firmware boot(const std::string& board, const std::string& log_dir, const std::string& out) {
    Firmware f;
    f.process = test::Process({test::binary("rigidlift-fw"), "--board", board, "--vehicle", "1",
                               "--hal", "host", "--world", "127.0.0.1:47310", "--key-file",
                               test::sharedKeyFile(), "--console", "pty", "--log", log_dir},
                              out);
    const long long end = test::monotonicNs() + 10'000'000'000LL;
    while (test::monotonicNs() < end && f.process.running()) {
        const std::string text = f.process.output();
        const std::size_t at = text.find("console: ");
        const std::size_t eol = at == std::string::npos ? at : text.find('\n', at);
        if (eol != std::string::npos) {
            f.pty = text.substr(at + 9, eol - at - 9);
            break;
        }
        test::sleepSeconds(0.02);
    }
    return f;
}

bool startsWith(const std::string& s, const std::string& prefix) {
    return s.rfind(prefix, 0) == 0;
}

}  // namespace

TEST_GROUP(ConsoleProcess){};

TEST(ConsoleProcess, SetSaveRestartGarbageFloodAndATornOverlay) {
    char dir[] = "/tmp/rl-console-XXXXXX";
    CHECK(::mkdtemp(dir) != nullptr);
    const std::string board = std::string(dir) + "/qdrone-pair.toml";
    std::ofstream(board) << test::slurp(test::source("board/qdrone-pair.toml"));
    const std::string overlay = std::string(dir) + "/qdrone-pair.params.toml";
    const std::string out = std::string(dir) + "/fw.out";

    {
        Firmware fw = boot(board, std::string(dir) + "/log", out);
        CHECK_TEXT(!fw.pty.empty(), fw.process.output().c_str());
        Terminal term(fw.pty);
        CHECK(term.ok());
        CHECK(term.sync());
        const std::string set = term.ask("set control.kp 7.5 5.56 35");
        CHECK_TEXT(startsWith(set, "OK revision 2"), set.c_str());
        STRCMP_EQUAL("OK control.kp = 7.5 5.56 35", term.ask("get control.kp").c_str());
        const std::string saved = term.ask("save");
        CHECK_TEXT(startsWith(saved, "OK saved to " + overlay), saved.c_str());

        // Garbage, an over-long line, a flood: ERR or dropped, nothing applied.
        CHECK(startsWith(term.ask(std::string("\x01\x02\xff\xfe junk", 9)), "ERR binary input"));
        CHECK(startsWith(term.ask(std::string(300, 'x')), "ERR line longer than 256 bytes"));
        CHECK(startsWith(term.ask("set control.kp 1e400 5 5"), "ERR control.kp"));
        CHECK(startsWith(term.ask("frobnicate"), "ERR unknown command"));
        std::mt19937 random(13);  // fixed: the same flood every run
        std::string flood(1 << 20, '\0');
        for (char& c : flood) {
            const unsigned r = random() % 300;
            c = r < 4 ? '\r' : static_cast<char>(random() & 0xFF);
        }
        term.send(flood);
        term.send("\x03");  // Ctrl-C: whatever line the flood left half typed
        term.read(1.0);
        CHECK_TEXT(fw.process.running(), fw.process.output().c_str());
        STRCMP_EQUAL("OK control.kp = 7.5 5.56 35", term.ask("get control.kp").c_str());
        STRCMP_EQUAL("OK control.k_r = 3.9", term.ask("get control.k_r").c_str());
        const std::string status = term.ask("status");
        CHECK_TEXT(startsWith(status, "OK status\r\nmode disarmed"), status.c_str());
        CHECK(status.find("parameters: revision 2") != std::string::npos);
        fw.process.signal(SIGINT);
        LONGS_EQUAL(0, fw.process.wait(10.0));
    }
    const std::string changes = test::slurp(std::string(dir) + "/log/params.csv");
    CHECK_TEXT(changes.find(",2,control.kp,6.9 5.56 35,7.5 5.56 35\n") != std::string::npos,
               changes.c_str());

    {  // Only rigidlift-fw applies an overlay: rigidlift-inspect reads the team
       // file alone, so its report (eq. 14's poles come from kp) is the shipped file's.
        const auto inspect = [&](const std::string& file, const char* tag) {
            const std::string path = std::string(dir) + "/inspect-" + tag + ".json";
            test::Process p({test::binary("rigidlift-inspect"), file}, path);
            LONGS_EQUAL(0, p.wait(10.0));
            return p.output();
        };
        CHECK(test::slurp(overlay).find("kp = [7.5, 5.56, 35]") != std::string::npos);
        const std::string with_overlay = inspect(board, "copy");
        CHECK(with_overlay.find("position_poles") != std::string::npos);
        CHECK(with_overlay == inspect(test::source("board/qdrone-pair.toml"), "shipped"));
    }

    {  // The saved value after a restart.
        Firmware fw = boot(board, std::string(dir) + "/log2", out);
        // Every run-time parameter of the team is in the overlay and comes back.
        const firmware::BoardConfig config = firmware::loadBoardConfig(board);
        int tunable = 0;
        for (const firmware::ParamSpec& p : firmware::parameterTable())
            tunable += p.tunable() && firmware::paramApplies(p, config) ? 1 : 0;
        CHECK(tunable >= 33);  // 33 on 2026-12-25 (control.ground_tilt_limit the last added)
        const std::string applied = "applied " + std::to_string(tunable) + " parameters from ";
        CHECK_TEXT(fw.process.output().find(applied + overlay) != std::string::npos,
                   fw.process.output().c_str());
        Terminal term(fw.pty);
        CHECK(term.sync());
        STRCMP_EQUAL("OK control.kp = 7.5 5.56 35", term.ask("get control.kp").c_str());
        fw.process.signal(SIGINT);
        LONGS_EQUAL(0, fw.process.wait(10.0));
    }

    {  // A torn overlay (cut mid-line) is ignored whole: the team file's value.
        std::string text = test::slurp(overlay);
        const std::size_t cut = text.find("kp = [7.5") + 6;
        std::ofstream(overlay, std::ios::trunc) << text.substr(0, cut);
        Firmware fw = boot(board, std::string(dir) + "/log3", out);
        const std::string boot_text = fw.process.output();
        CHECK_TEXT(
            boot_text.find(overlay + ":") != std::string::npos &&
                boot_text.find("overlay ignored, booting on the team file") != std::string::npos,
            boot_text.c_str());
        Terminal term(fw.pty);
        CHECK(term.sync());
        STRCMP_EQUAL("OK control.kp = 6.9 5.56 35", term.ask("get control.kp").c_str());
        fw.process.signal(SIGINT);
        LONGS_EQUAL(0, fw.process.wait(10.0));
    }
    std::system((std::string("rm -rf ") + dir).c_str());
}
