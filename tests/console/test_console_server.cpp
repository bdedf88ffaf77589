// The console server over a real pseudo-terminal: the test opens the slave
// as picocom would and types at the server's master (hal/linux's
// openConsolePty), the recording handler stands for the interpreter.
#include "firmware/console/console_server.hpp"

#include <time.h>

#include <optional>
#include <random>
#include <string>

#include "console/pty_client.hpp"
#include "hal/linux/serial_console.hpp"

#include <CppUTest/TestHarness.h>

using namespace rigidlift::firmware::console;
using namespace console_test;
using rigidlift::hal::linux_board::openConsolePty;

namespace {

// The CPU time this process uses while it sleeps `wall`: only the server
// thread runs meanwhile. A spinning server uses about `wall`; a loaded machine
// can only make it less.
double cpuSecondsOver(std::chrono::milliseconds wall) {
    timespec begin{}, end{};
    ::clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &begin);
    std::this_thread::sleep_for(wall);
    ::clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &end);
    return static_cast<double>(end.tv_sec - begin.tv_sec) +
           1e-9 * static_cast<double>(end.tv_nsec - begin.tv_nsec);
}

const std::string kGreeting = std::string(kConsoleBanner) + std::string(kConsolePrompt);

}  // namespace

TEST_GROUP(ConsoleServer) {
    RecordingHandler handler;
    std::string slave_path;
    std::optional<ConsoleServer> server;
    Terminal client;

    void teardown() override {
        server.reset();
    }  // stopped before the leak check

    // The server on a new pty, started; the client attached and greeted.
    void startAndAttach() {
        std::string error;
        const int master = openConsolePty(slave_path, error);
        CHECK_TEXT(master >= 0, error.c_str());
        server.emplace(master, handler);
        server->start();
        CHECK(client.open(slave_path));
        CHECK(client.readUntil(kGreeting) != std::string::npos);
    }
    // Sends `typed` and returns everything the server sent back up to and
    // including the prompt that follows `until`.
    std::string exchange(std::string_view typed, std::string_view until) {
        const std::size_t from = client.received().size();
        CHECK(client.send(typed));
        const std::size_t end =
            client.readUntil(std::string(until) + std::string(kConsolePrompt), from);
        CHECK_TEXT(end != std::string::npos, client.received().substr(from).c_str());
        return client.received().substr(from, end - from);
    }
};

TEST(ConsoleServer, ALineIsAnsweredWithExactlyThatText) {
    startAndAttach();
    const std::string reply = exchange("status\r", "got: status\r\n");
    STRCMP_EQUAL("status\r\ngot: status\r\nrigidlift> ", reply.c_str());
    STRCMP_EQUAL("status", handler.last().c_str());
    CHECK_EQUAL(1u, handler.calls());
    CHECK_EQUAL(1u, server->counters().lines);
    // CR LF (a terminal sending both) is one line end: no second prompt.
    STRCMP_EQUAL("x\r\ngot: x\r\nrigidlift> ", exchange("x\r\n", "got: x\r\n").c_str());
    STRCMP_EQUAL("\r\nrigidlift> ", exchange("\r", "\r\n").c_str());  // empty: a new prompt
    CHECK_EQUAL(2u, handler.calls());
}

TEST(ConsoleServer, BackspaceAndCtrlUEditTheLine) {
    startAndAttach();
    const std::string reply = exchange("statx\x7fus\r", "got: status\r\n");
    STRCMP_EQUAL("statx\b \bus\r\ngot: status\r\nrigidlift> ", reply.c_str());
    exchange("garbage\x15help\r", "got: help\r\n");
    STRCMP_EQUAL("help", handler.last().c_str());
    CHECK_EQUAL(2u, handler.calls());
}

TEST(ConsoleServer, CtrlCClearsTheLine) {
    startAndAttach();
    STRCMP_EQUAL("arm^C\r\nrigidlift> ", exchange("arm\x03", "^C\r\n").c_str());
    CHECK_EQUAL(1u, server->counters().cancelled);
    exchange("help\r", "got: help\r\n");
    CHECK_EQUAL(1u, handler.calls());
    STRCMP_EQUAL("help", handler.last().c_str());
}

TEST(ConsoleServer, A300ByteLineIsTooLongAndNeverHandled) {
    startAndAttach();
    const std::string reply = exchange(std::string(300, 'a') + "\r", std::string(kConsoleTooLong));
    STRCMP_EQUAL(
        (std::string(256, 'a') + "\r\n" + std::string(kConsoleTooLong) + "rigidlift> ").c_str(),
        reply.c_str());
    CHECK_EQUAL(0u, handler.calls());
    CHECK_EQUAL(1u, server->counters().too_long);
}

TEST(ConsoleServer, BinaryGarbageIsRefused) {
    startAndAttach();
    const std::string reply = exchange("ab\x01\xff\x1b[A\r", std::string(kConsoleBinary));
    STRCMP_EQUAL(("ab\r\n" + std::string(kConsoleBinary) + "rigidlift> ").c_str(), reply.c_str());
    CHECK_EQUAL(0u, handler.calls());
    CHECK_EQUAL(1u, server->counters().binary);
}

TEST(ConsoleServer, AnswersGetCrLfAndAHandlerExceptionIsAnError) {
    startAndAttach();
    handler.setPadding(0);
    handler.throwOn("boom");
    STRCMP_EQUAL("boom\r\nERR handler failed\r\nrigidlift> ",
                 exchange("boom\r", "ERR handler failed\r\n").c_str());
    exchange("after\r", "got: after\r\n");  // still serving
}

TEST(ConsoleServer, AFloodOfRandomBytesLeavesItServing) {
    startAndAttach();
    // 1 MB: mostly printable, some line ends, runs over 256 bytes, and any
    // byte at all (control codes, Ctrl-C, Ctrl-U, ESC, >= 0x80).
    std::mt19937 random(1313);
    std::uniform_int_distribution<int> kind(0, 99);
    std::uniform_int_distribution<int> any(0, 255);
    std::uniform_int_distribution<int> printable(0x20, 0x7E);
    std::string flood;
    flood.reserve(1 << 20);
    while (flood.size() < (1u << 20)) {
        const int k = kind(random);
        if (k == 99) {  // now and then a run longer than a line
            for (int n = 0; n < 300; ++n) flood += static_cast<char>(printable(random));
            continue;
        }
        flood += static_cast<char>(k < 80   ? printable(random)
                                   : k < 83 ? '\r'
                                   : k < 85 ? '\n'
                                            : any(random));
    }
    CHECK(client.send(flood));  // reads the echo meanwhile
    const std::size_t from = client.received().size();
    CHECK(
        client.send("\x03"
                    "help\r"));
    CHECK(client.readUntil("got: help\r\nrigidlift> ", from) != std::string::npos);
    CHECK(server->counters().bytes_in >= flood.size());
    CHECK(handler.calls() > 0);
    CHECK(handler.longest() <= LineEditor::kMaxLine);
    CHECK_FALSE(handler.sawNonPrintable());
    const ConsoleServer::Counters c = server->counters();
    CHECK(c.too_long > 0);
    CHECK(c.binary > 0);
}

TEST(ConsoleServer, AStalledClientNeverBlocksTheServer) {
    handler.setPadding(200);  // 200-odd bytes an answer: 600 kB for 3000 lines
    startAndAttach();
    constexpr std::size_t kLines = 3000;
    std::string lines;
    for (std::size_t k = 0; k < kLines; ++k) lines += "status\r";
    CHECK(client.send(lines, /*read_while_waiting=*/false));  // and never reads
    CHECK_TEXT(waitFor([&] { return handler.calls() == kLines; }, std::chrono::seconds(20)),
               std::to_string(handler.calls()).c_str());
    CHECK(server->counters().bytes_dropped > 0);
    CHECK_EQUAL(kLines, server->counters().lines);
    // Waiting for the client to read is a poll(), not a loop on EAGAIN.
    const double cpu = cpuSecondsOver(std::chrono::milliseconds(500));
    CHECK_TEXT(cpu < 0.2, std::to_string(cpu).c_str());
    // Once the client reads again, the server answers as before. While the
    // old output (up to 64 KiB and the kernel's buffer) drains, the answer
    // may still be dropped: ask again until it comes.
    handler.setPadding(0);
    CHECK(waitFor([&] {
        const std::size_t from = client.received().size();
        return client.send("help\r") &&
               client.readUntil("got: help\r\nrigidlift> ", from, std::chrono::milliseconds(200)) !=
                   std::string::npos;
    }));
}

TEST(ConsoleServer, AClientLeavingAndComingBackIsServedWithoutSpinning) {
    startAndAttach();
    exchange("one\r", "got: one\r\n");
    CHECK_EQUAL(0u, server->counters().eio_waits);
    client.close();
    const auto closed = Clock::now();
    // POLLHUP stays set while nobody has the slave open: the wait must be a sleep.
    CHECK(cpuSecondsOver(std::chrono::milliseconds(300)) < 0.15);
    CHECK(waitFor([&] { return server->counters().eio_waits >= 4; }));
    const std::uint64_t waits = server->counters().eio_waits;
    const auto waited_ms =
        std::chrono::duration_cast<std::chrono::milliseconds>(Clock::now() - closed).count();
    // Each wait sleeps 50 ms, so there cannot be more than one per 50 ms
    // (plus the one in progress): a spinning server would count thousands.
    CHECK_TEXT(waits <= static_cast<std::uint64_t>(waited_ms / ConsoleServer::kHangupWaitMs) + 2,
               (std::to_string(waits) + " waits in " + std::to_string(waited_ms) + " ms").c_str());

    Terminal again;
    CHECK(again.open(slave_path));
    CHECK(again.readUntil(kGreeting) != std::string::npos);  // greeted anew
    CHECK(again.send("two\r"));
    CHECK(again.readUntil("two\r\ngot: two\r\nrigidlift> ") != std::string::npos);
    CHECK_EQUAL(2u, handler.calls());
}

TEST(ConsoleServer, StopIsPromptIdempotentAndRestartable) {
    startAndAttach();
    const auto begin = Clock::now();
    server->stop();
    // Within a poll timeout; generous for a loaded machine.
    CHECK(Clock::now() - begin < std::chrono::seconds(2));
    server->stop();
    const std::size_t from = client.received().size();
    server->start();
    CHECK(client.readUntil(kGreeting, from) != std::string::npos);
    exchange("x\r", "got: x\r\n");
}

TEST(ConsoleServer, WithoutAClientItStopsToo) {
    std::string error;
    const int master = openConsolePty(slave_path, error);
    CHECK(master >= 0);
    ConsoleServer lonely(master, handler);
    lonely.start();
    lonely.stop();
    lonely.stop();
}
