// The parameter overlay (issue 13, `save`): saved crash-safely beside the team
// file, read back bitwise, and ignored whole, the configuration untouched, on
// any problem. Every test works on a copy of board/qdrone-pair.toml in its own
// temporary directory; nothing is written into board/.
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <bit>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "firmware/config/board_config.hpp"
#include "firmware/config/param_overlay.hpp"
#include "firmware/config/parameters.hpp"
#include "firmware/link_protocol.hpp"

#include "test_data.hpp"

#include <CppUTest/TestHarness.h>

using namespace rigidlift;
using namespace rigidlift::firmware;
namespace fs = std::filesystem;

namespace {

std::string readText(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    std::ostringstream s;
    s << in.rdbuf();
    return s.str();
}

void writeText(const std::string& path, const std::string& text) {
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out << text;
}

// The bits of every parameter of the table (tunable or boot-only), in table order.
std::vector<std::uint64_t> parameterBits(const BoardConfig& config) {
    std::vector<std::uint64_t> bits;
    for (const ParamSpec& p : parameterTable()) {
        const double* v = p.value(config);
        for (int k = 0; k < paramWidth(p.shape); ++k)
            bits.push_back(std::bit_cast<std::uint64_t>(v[k]));
    }
    return bits;
}

// The run-time parameters of the pair: the team-wide ones and its two
// vehicles' weights (a team of fewer than 8 vehicles has fewer weights).
int tunableCount() {
    const BoardConfig pair =
        loadBoardConfig(rigidlift::test::testDataPath("board/qdrone-pair.toml"));
    int n = 0;
    for (const ParamSpec& p : parameterTable()) n += p.tunable() && paramApplies(p, pair) ? 1 : 0;
    return n;
}

// `text` with the line starting with `prefix` replaced by `line` (no newline).
std::string withLine(const std::string& text, const std::string& prefix, const std::string& line) {
    std::size_t at = text.rfind("\n" + prefix, std::string::npos);
    if (at == std::string::npos) return "<<test bug: no line '" + prefix + "'>>";
    ++at;
    const std::size_t end = text.find('\n', at);
    return text.substr(0, at) + line + text.substr(end);
}

// `text` with `insert` (whole lines) right after the line `after`.
std::string withInserted(const std::string& text, const std::string& after,
                         const std::string& insert) {
    const std::size_t at = text.find(after + "\n");
    if (at == std::string::npos) return "<<test bug: no line '" + after + "'>>";
    return text.substr(0, at + after.size() + 1) + insert + text.substr(at + after.size() + 1);
}

// 1-based line of the first line of `text` starting with `prefix`.
int lineStarting(const std::string& text, const std::string& prefix) {
    std::size_t at = text.rfind("\n" + prefix);
    if (at == std::string::npos) return 0;
    return static_cast<int>(
               std::count(text.begin(), text.begin() + static_cast<long>(at) + 1, '\n')) +
           1;
}

}  // namespace

TEST_GROUP(ParamOverlay) {
    std::string dir;
    std::string team;     // the copy of the pair's team file
    std::string overlay;  // beside it

    void setup() override {
        std::string pattern = (fs::temp_directory_path() / "rigidlift-overlay-XXXXXX").string();
        CHECK(::mkdtemp(pattern.data()) != nullptr);
        dir = pattern;
        team = dir + "/qdrone-pair.toml";
        writeText(team, readText(rigidlift::test::testDataPath("board/qdrone-pair.toml")));
        overlay = overlayPathFor(team);
    }
    void teardown() override {
        ::chmod(dir.c_str(), 0755);
        std::error_code ignored;
        fs::remove_all(dir, ignored);
    }

    // The pair's configuration with the overlay saved from it, and its text.
    std::string savedText() {
        const BoardConfig config = loadBoardConfig(team);
        std::string error;
        CHECK_TEXT(saveOverlay(config, overlay, error), error.c_str());
        return readText(overlay);
    }

    // `text` as the overlay is ignored whole: the message names the overlay, a
    // line (when `line` > 0), `key` and `reason`; no parameter changed.
    void expectIgnored(const std::string& text, const std::string& key, const std::string& reason,
                       int line) {
        writeText(overlay, text);
        BoardConfig config = loadBoardConfig(team);
        const std::vector<std::uint64_t> before = parameterBits(config);
        const OverlayResult r = applyOverlay(overlay, config);
        const std::string context = "message was: '" + r.message + "'";
        CHECK_TEXT(r.status == OverlayResult::Status::kIgnored, context.c_str());
        CHECK_EQUAL(0, r.applied);
        const std::string where =
            line > 0 ? overlay + ":" + std::to_string(line) + ":" : overlay + ": ";
        CHECK_TEXT(r.message.rfind(where, 0) == 0,
                   (context + ", expected it to start with " + where).c_str());
        if (!key.empty())
            CHECK_TEXT(r.message.find(" " + key + ": ") != std::string::npos, context.c_str());
        CHECK_TEXT(r.message.find(reason) != std::string::npos, context.c_str());
        CHECK_TEXT(before == parameterBits(config), context.c_str());
    }
};

TEST(ParamOverlay, PathIsBesideTheTeamFile) {
    STRCMP_EQUAL("board/qdrone-pair.params.toml", overlayPathFor("board/qdrone-pair.toml").c_str());
    STRCMP_EQUAL("pair.params.toml", overlayPathFor("pair.toml").c_str());
    STRCMP_EQUAL("/x/team.params.toml", overlayPathFor("/x/team").c_str());
}

TEST(ParamOverlay, NoFileIsAbsent) {
    BoardConfig config = loadBoardConfig(team);
    const std::vector<std::uint64_t> before = parameterBits(config);
    const OverlayResult r = applyOverlay(overlay, config);
    CHECK(r.status == OverlayResult::Status::kAbsent);
    STRCMP_EQUAL("", r.message.c_str());
    CHECK(before == parameterBits(config));
}

TEST(ParamOverlay, RoundTripGivesTheSavedValuesBitwise) {
    BoardConfig config = parseBoardConfig(readText(team), team);
    const control::Vec3 kp(7.1, 0.1 + 0.2, 33.0 / 7.0);  // digits %.6g would lose
    const double k_r = 4.2 / 3.0;
    config.gains.kp = kp;
    config.gains.k_r = k_r;
    std::string error;
    CHECK_TEXT(saveOverlay(config, overlay, error), error.c_str());

    BoardConfig fresh = loadBoardConfig(team);
    const BoardConfig untouched = fresh;
    const OverlayResult r = applyOverlay(overlay, fresh);
    CHECK_TEXT(r.status == OverlayResult::Status::kApplied, r.message.c_str());
    CHECK_EQUAL(tunableCount(), r.applied);
    STRCMP_EQUAL(("applied " + std::to_string(tunableCount()) + " parameters from " + overlay +
                  " (saved against qdrone-pair.toml)")
                     .c_str(),
                 r.message.c_str());
    for (int k = 0; k < 3; ++k)
        CHECK(std::bit_cast<std::uint64_t>(kp(k)) ==
              std::bit_cast<std::uint64_t>(fresh.gains.kp(k)));
    CHECK(std::bit_cast<std::uint64_t>(k_r) == std::bit_cast<std::uint64_t>(fresh.gains.k_r));
    // Every other parameter is the team file's, bit for bit.
    BoardConfig expected = untouched;
    expected.gains.kp = kp;
    expected.gains.k_r = k_r;
    CHECK(parameterBits(expected) == parameterBits(fresh));

    const std::string text = readText(overlay);
    char hash[64];
    std::snprintf(hash, sizeof hash, "team_file_hash = \"0x%016llx\"\n",
                  static_cast<unsigned long long>(link::teamFileHash(untouched.text)));
    CHECK_TEXT(text.find(hash) != std::string::npos, text.c_str());
    CHECK(text.find("team_file = \"qdrone-pair.toml\"\n") != std::string::npos);
    CHECK(text.find("\n[control]\n") != std::string::npos);
    CHECK(text.find("\n[airframe]\n") != std::string::npos);
    CHECK(text.find("\n[timeouts]\n") != std::string::npos);
    CHECK(text.find("\narm_length") == std::string::npos);  // boot-only: not written
    CHECK(text.rfind("# ", 0) == 0);                        // the header comment
}

TEST(ParamOverlay, SaveLeavesNoTemporaryFileAndReplacesTheOverlay) {
    BoardConfig config = loadBoardConfig(team);
    std::string error;
    CHECK_TEXT(saveOverlay(config, overlay, error), error.c_str());
    config.gains.k_omega = 1.25;
    CHECK_TEXT(saveOverlay(config, overlay, error), error.c_str());
    std::vector<std::string> names;
    for (const auto& entry : fs::directory_iterator(dir)) names.push_back(entry.path().filename());
    std::sort(names.begin(), names.end());
    CHECK_EQUAL(2u, names.size());
    STRCMP_EQUAL("qdrone-pair.params.toml", names[0].c_str());
    STRCMP_EQUAL("qdrone-pair.toml", names[1].c_str());
    CHECK(readText(overlay).find("\nk_omega = 1.25\n") != std::string::npos);
    struct stat info {};
    CHECK_EQUAL(0, ::stat(overlay.c_str(), &info));
    const mode_t mask = ::umask(0);
    ::umask(mask);
    CHECK_EQUAL(static_cast<int>(0644 & ~mask), static_cast<int>(info.st_mode & 0777));
}

TEST(ParamOverlay, SaveIntoAMissingDirectoryFailsNamingThePath) {
    const BoardConfig config = loadBoardConfig(team);
    const std::string path = dir + "/missing/qdrone-pair.params.toml";
    std::string error;
    CHECK_FALSE(saveOverlay(config, path, error));
    CHECK_TEXT(error.find(path) != std::string::npos, error.c_str());
    CHECK_TEXT(error.find("No such file or directory") != std::string::npos, error.c_str());
}

TEST(ParamOverlay, SaveIntoAReadOnlyDirectoryFailsNamingThePath) {
    // root bypasses directory permissions (CAP_DAC_OVERRIDE): the save would
    // succeed and the test would prove nothing, so it is skipped there.
    if (::geteuid() == 0) return;
    const BoardConfig config = loadBoardConfig(team);
    CHECK_EQUAL(0, ::chmod(dir.c_str(), 0555));
    std::string error;
    CHECK_FALSE(saveOverlay(config, overlay, error));
    CHECK_TEXT(error.find(overlay) != std::string::npos, error.c_str());
    CHECK_TEXT(error.find("Permission denied") != std::string::npos, error.c_str());
    ::chmod(dir.c_str(), 0755);
    CHECK(!fs::exists(overlay));
}

TEST(ParamOverlay, TornOverlayIsIgnoredWhole) {
    const std::string text = savedText();
    const BoardConfig base = loadBoardConfig(team);
    const std::vector<std::uint64_t> before = parameterBits(base);
    // Every line boundary, and three cuts inside every line: one character in,
    // the middle, one character short of the newline.
    std::vector<std::size_t> cuts;
    for (std::size_t start = 0; start < text.size();) {
        const std::size_t end = text.find('\n', start);  // the saved text ends with one
        cuts.push_back(start);
        for (const std::size_t inside : {start + 1, (start + end) / 2, end - 1}) {
            if (inside > start && inside < end) cuts.push_back(inside);
        }
        start = end + 1;
    }
    std::sort(cuts.begin(), cuts.end());
    cuts.erase(std::unique(cuts.begin(), cuts.end()), cuts.end());
    int mid_line_cuts = 0;
    for (const std::size_t cut : cuts) {
        writeText(overlay, text.substr(0, cut));
        BoardConfig config = base;
        const OverlayResult r = applyOverlay(overlay, config);
        const std::string context = "cut at byte " + std::to_string(cut) + ": '" + r.message + "'";
        CHECK_TEXT(r.status == OverlayResult::Status::kIgnored, context.c_str());
        CHECK_TEXT(r.message.rfind(overlay + ":", 0) == 0, context.c_str());
        CHECK_TEXT(before == parameterBits(config), context.c_str());
        if (cut > 0 && text[cut - 1] != '\n') {
            // Cut mid-line: the message names the line it ends in.
            ++mid_line_cuts;
            const int line = static_cast<int>(std::count(
                                 text.begin(), text.begin() + static_cast<long>(cut), '\n')) +
                             1;
            const std::string where = overlay + ":" + std::to_string(line) + ":";
            CHECK_TEXT(r.message.rfind(where, 0) == 0, context.c_str());
        }
    }
    CHECK(mid_line_cuts > 60);
}

TEST(ParamOverlay, SyntaxErrorNamesFileLineAndColumn) {
    const std::string text = savedText();
    const int line = lineStarting(text, "kp = ");
    const std::string broken = withLine(text, "kp = ", "kp = [6.9, 5.56 35.0]");
    expectIgnored(broken, "", "TOML syntax error", line);
    // toml++ stops at "35.0", column 17 of that line.
    BoardConfig config = loadBoardConfig(team);
    const OverlayResult r = applyOverlay(overlay, config);
    const std::string where = overlay + ":" + std::to_string(line) + ":17: ";
    CHECK_TEXT(r.message.rfind(where, 0) == 0, r.message.c_str());
}

TEST(ParamOverlay, UnknownKeyOrTableIsIgnoredWhole) {
    const std::string text = savedText();
    const std::string with_key = withInserted(text, "[control]", "kq = [1, 2, 3]\n");
    expectIgnored(with_key, "control.kq", "unknown key", lineStarting(with_key, "kq = "));
    const std::string with_table = text + "\n[sim]\nwind = 1.0\n";
    expectIgnored(with_table, "sim", "unknown key", lineStarting(with_table, "[sim]"));
    const std::string with_root =
        withInserted(text, "team_file = \"qdrone-pair.toml\"", "owner = \"x\"\n");
    expectIgnored(with_root, "owner", "unknown key", lineStarting(with_root, "owner = "));
}

TEST(ParamOverlay, BootOnlyKeyIsIgnoredWhole) {
    const std::string text = withInserted(savedText(), "[airframe]", "arm_length = 0.14\n");
    expectIgnored(text, "airframe.arm_length",
                  "is read from the team file only, not settable in an overlay",
                  lineStarting(text, "arm_length = "));
}

TEST(ParamOverlay, OutOfRangeValueIsIgnoredWhole) {
    const std::string text = savedText();
    expectIgnored(withLine(text, "max_tilt = ", "max_tilt = 2"), "control.max_tilt",
                  "must be in (0, 1.5708) (got 2)", lineStarting(text, "max_tilt = "));
}

TEST(ParamOverlay, NonFiniteValueIsIgnoredWhole) {
    const std::string text = savedText();
    expectIgnored(withLine(text, "max_tilt = ", "max_tilt = nan"), "control.max_tilt",
                  "must be finite", lineStarting(text, "max_tilt = "));
    expectIgnored(withLine(text, "k_r = ", "k_r = inf"), "control.k_r", "must be finite",
                  lineStarting(text, "k_r = "));
    const std::string in_vector = withLine(text, "kd = ", "kd = [10.8,\n  -inf, 23.3]");
    expectIgnored(in_vector, "control.kd[1]", "must be finite", lineStarting(text, "kd = ") + 1);
}

TEST(ParamOverlay, WrongArityOrTypeIsIgnoredWhole) {
    const std::string text = savedText();
    const int kp_line = lineStarting(text, "kp = ");
    expectIgnored(withLine(text, "kp = ", "kp = [6.9, 5.56]"), "control.kp",
                  "takes 3 values (got 2)", kp_line);
    expectIgnored(withLine(text, "kp = ", "kp = 6.9"), "control.kp",
                  "expected an array of 3 numbers, got a number", kp_line);
    expectIgnored(withLine(text, "k_r = ", "k_r = [3.9]"), "control.k_r",
                  "expected a number, got an array", lineStarting(text, "k_r = "));
    expectIgnored(withLine(text, "kp = ", "kp = [6.9, \"5.56\", 35]"), "control.kp[1]",
                  "expected a number, got a string", kp_line);
}

TEST(ParamOverlay, UnstableSetIsIgnoredWhole) {
    // The pair's kp, ki with K_d,x = 0.1: Kd (Kp + Ki) = 0.74 < m Ki = 1.33 on x.
    const std::string text = withLine(savedText(), "kd = ", "kd = [0.1, 7.87, 23.3]");
    expectIgnored(text, "control.kp/ki/kd", "unstable on the x axis", lineStarting(text, "kp = "));
}

TEST(ParamOverlay, ChangedTeamFileIgnoresTheOverlay) {
    const std::string text = savedText();
    writeText(team, readText(team) + "# retuned after the save\n");
    expectIgnored(text, "team_file_hash", "the team file has changed since the save",
                  lineStarting(text, "team_file_hash = "));
    BoardConfig config = loadBoardConfig(team);
    const OverlayResult r = applyOverlay(overlay, config);
    CHECK_TEXT(r.message.find("team file qdrone-pair.toml") != std::string::npos,
               r.message.c_str());
    CHECK_TEXT(r.message.find(team + " now hashes to") != std::string::npos, r.message.c_str());
}

TEST(ParamOverlay, MissingOrMalformedHashIgnoresTheOverlay) {
    const std::string text = savedText();
    const std::string hash_prefix = "team_file_hash = ";
    const std::size_t at = text.find(hash_prefix);
    const std::string without = text.substr(0, at) + text.substr(text.find('\n', at) + 1);
    expectIgnored(without, "team_file_hash", "does not record the team file", 0);
    expectIgnored(withLine(text, hash_prefix, "team_file_hash = \"12\""), "team_file_hash",
                  "expected \"0x\" and 16 hex digits", lineStarting(text, hash_prefix));
}

TEST(ParamOverlay, ParameterCountMustMatch) {
    // A file cut at a line boundary parses; its count gives it away.
    const std::string text = savedText();
    const std::size_t last = text.rfind('\n', text.size() - 2);
    expectIgnored(text.substr(0, last + 1), "parameter_count",
                  "parameters, the overlay holds " + std::to_string(tunableCount() - 1),
                  lineStarting(text, "parameter_count = "));
}

TEST(ParamOverlay, ReadersNeverSeeATornOverlayWhileSaving) {
    // A child saves two alternating sets as fast as it can for 0.7 s; the
    // parent reads, parses and applies the overlay meanwhile. rename() swaps
    // whole files: every read is one of the two sets, complete.
    BoardConfig a = loadBoardConfig(team);
    a.gains.kp(0) = 7.25;
    a.gains.k_r = 4.5;
    BoardConfig b = a;
    b.gains.kp(0) = 6.5;
    b.gains.k_r = 3.5;
    std::string error;
    CHECK_TEXT(saveOverlay(a, overlay, error), error.c_str());
    std::fflush(nullptr);
    const pid_t child = ::fork();
    CHECK(child >= 0);
    if (child == 0) {
        const auto until = std::chrono::steady_clock::now() + std::chrono::milliseconds(700);
        std::string child_error;
        int saves = 0;
        while (std::chrono::steady_clock::now() < until) {
            if (!saveOverlay(saves % 2 ? a : b, overlay, child_error)) ::_exit(1);
            ++saves;
        }
        ::_exit(saves > 1 ? 0 : 2);
    }
    const BoardConfig base = loadBoardConfig(team);
    int reads = 0, seen_a = 0, seen_b = 0;
    std::string failure;
    int status = 0;
    bool done = false;
    while (!done && failure.empty()) {
        done = ::waitpid(child, &status, WNOHANG) == child;  // one more read after it exits
        BoardConfig config = base;
        const OverlayResult r = applyOverlay(overlay, config);
        ++reads;
        if (r.status != OverlayResult::Status::kApplied) {
            failure = "read " + std::to_string(reads) + ": " + r.message;
        } else if (config.gains.kp(0) == 7.25 && config.gains.k_r == 4.5) {
            ++seen_a;
        } else if (config.gains.kp(0) == 6.5 && config.gains.k_r == 3.5) {
            ++seen_b;
        } else {
            failure = "read " + std::to_string(reads) + ": a mixture of the two sets";
        }
    }
    if (!done) {
        ::kill(child, SIGKILL);
        ::waitpid(child, &status, 0);
    }
    CHECK_TEXT(failure.empty(), failure.c_str());
    CHECK_TEXT(WIFEXITED(status) && WEXITSTATUS(status) == 0, "the saving child failed");
    CHECK_EQUAL(reads, seen_a + seen_b);
    CHECK(reads > 1);
    // No temporary file survives the child's saves.
    int files = 0;
    for (const auto& entry : fs::directory_iterator(dir)) files += entry.is_regular_file() ? 1 : 0;
    CHECK_EQUAL(2, files);
}

TEST(ParamOverlay, AnAccelMatchSavedAsAScalarIsReadOnEveryAxis) {
    // control.accel_match was one 0/1 for all axes until it became per axis
    // (docs/robustness.md, cause 9). An overlay saved then holds
    // "accel_match = 1": it keeps its meaning, 1 1 1, and is not thrown away
    // with every other tuned value.
    const std::string text = savedText();
    writeText(overlay, withLine(text, "accel_match = ", "accel_match = 1"));
    BoardConfig config = loadBoardConfig(team);
    const OverlayResult r = applyOverlay(overlay, config);
    CHECK_TEXT(r.status == OverlayResult::Status::kApplied, r.message.c_str());
    CHECK(config.gains.accel_match == control::Vec3(1, 1, 1));
    // The scalar is checked as every axis is.
    expectIgnored(withLine(text, "accel_match = ", "accel_match = 0.5"), "control.accel_match",
                  "must be 0 or 1 on each axis (got 0.5 on x)",
                  lineStarting(text, "accel_match = "));
    // Other vectors still take arrays only.
    expectIgnored(withLine(text, "kp = ", "kp = 6.9"), "control.kp",
                  "expected an array of 3 numbers, got a number", lineStarting(text, "kp = "));
}
