// Console lines (firmware/console/line_editor, firmware/tuning/console_commands
// and param_store): bytes a terminal on the serial console can send. The
// first byte sets the vehicle's state (bit 0: armed, bit 1: flight commands
// allowed); the rest goes byte by byte into the line editor, and every line
// it completes into the console's commands over a fresh ParamStore of
// board/qdrone-pair.toml. Invariants: a line is 1..256 printable ASCII
// characters; the echo is printable ASCII, "\b \b", "^C" or CR LF; every
// answer begins with OK or ERR.
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

#include "firmware/config/board_config.hpp"
#include "firmware/console/line_editor.hpp"
#include "firmware/tuning/console_commands.hpp"
#include "firmware/tuning/param_store.hpp"
#include "fuzz_check.hpp"

namespace fw = rigidlift::firmware;

namespace {

class FuzzTarget : public fw::tuning::ConsoleTarget {
  public:
    explicit FuzzTarget(bool armed) : armed_(armed) {}
    bool armed() const override { return armed_; }
    bool apply(const fw::LeaderTunables&, std::string&) override { return true; }
    std::string status() const override { return "mode disarmed"; }
    bool save(const fw::BoardConfig&, std::string& message) override {
        message = "saved";
        return true;
    }
    bool setLogging(bool, std::string& message) override {
        message = "logging";
        return true;
    }
    bool command(fw::GroundCommandKind, std::string& message) override {
        message = "sent";
        return true;
    }

  private:
    bool armed_;
};

const fw::BoardConfig& board() {
    static const fw::BoardConfig b =
        fw::loadBoardConfig(std::string(RIGIDLIFT_SOURCE_DIR) + "/board/qdrone-pair.toml");
    return b;
}

bool printable(char c) {
    return c >= 0x20 && c <= 0x7E;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    if (size == 0) return 0;
    FuzzTarget target((data[0] & 1) != 0);
    fw::tuning::ParamStore store(board(), board());
    fw::tuning::ConsoleCommands commands(store, target, (data[0] & 2) != 0);
    fw::console::LineEditor editor;
    for (std::size_t k = 1; k < size; ++k) {
        const fw::console::LineEditor::Step step = editor.feed(data[k]);
        for (std::size_t i = 0; i < step.echo.size(); ++i) {
            const char c = step.echo[i];
            RIGIDLIFT_FUZZ_CHECK(printable(c) || c == '\b' || c == '\r' || c == '\n',
                                 "the echo holds a control byte");
        }
        if (step.event != fw::console::LineEvent::kLine) continue;
        RIGIDLIFT_FUZZ_CHECK(
            !step.line.empty() && step.line.size() <= fw::console::LineEditor::kMaxLine,
            "a line of a length out of 1..256");
        for (char c : step.line)
            RIGIDLIFT_FUZZ_CHECK(printable(c), "a line holds a non-printable byte");
        const std::string answer = commands.execute(step.line);
        RIGIDLIFT_FUZZ_CHECK(answer.compare(0, 2, "OK") == 0 || answer.compare(0, 3, "ERR") == 0,
                             "an answer that is neither OK nor ERR");
    }
    return 0;
}
