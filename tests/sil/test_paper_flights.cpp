// The paper's two flights (Section 4) flown by rigidlift-sim as a real process,
// asserted from its log.csv (the world's true state against the reference).
#include <cmath>
#include <map>
#include <sstream>

#include "sim_run.hpp"

#include <CppUTest/TestHarness.h>

using namespace rigidlift;

namespace {

struct Figures {
    double peak[3] = {0, 0, 0};   // max |error| from t = 5 s on, x y z
    double final[3] = {0, 0, 0};  // |error| in the last row
    int rows = 0;
};

// Reads log.csv's x, y, z and xd, yd, zd columns by name.
Figures figuresOf(const std::string& csv) {
    std::istringstream in(csv);
    std::string line;
    std::getline(in, line);
    std::map<std::string, int> col;
    {
        std::istringstream h(line);
        std::string name;
        for (int k = 0; std::getline(h, name, ','); ++k) col[name] = k;
    }
    const char* axes[3] = {"x", "y", "z"};
    Figures f;
    while (std::getline(in, line)) {
        std::vector<double> v;
        std::istringstream r(line);
        std::string cell;
        while (std::getline(r, cell, ',')) v.push_back(std::strtod(cell.c_str(), nullptr));
        for (int a = 0; a < 3; ++a) {
            const double e = std::abs(v[col[axes[a]]] - v[col[std::string(axes[a]) + "d"]]);
            if (v[col["t"]] >= 5.0) f.peak[a] = std::max(f.peak[a], e);
            f.final[a] = e;
        }
        ++f.rows;
    }
    return f;
}

Figures fly(const char* scenario, const char* tag) {
    const std::string out = "/tmp/rigidlift-paper-" + std::to_string(::getpid()) + "-" + tag;
    const auto r = test::runSim("--board " + test::source("board/qdrone-pair-tuned.toml") +
                                    " --scenario " + test::source(scenario) + " --out " + out,
                                tag);
    CHECK_EQUAL_TEXT(0, r.status, r.err.c_str());  // completed, no crash
    const Figures f = figuresOf(test::slurp(out + "/log.csv"));
    std::system(("rm -rf " + out).c_str());
    return f;
}

}  // namespace

TEST_GROUP(PaperFlights){};

TEST(PaperFlights, StairInXKeepsYAndZWithinFiveCentimetres) {
    const Figures f = fly("board/scenarios/paper-x.toml", "x");
    CHECK_EQUAL(3000, f.rows);  // 30 s at 100 Hz
    // Section 4: y and z within 5 cm from hover (5 s) on; x follows a stair of
    // 0.1 m steps, so its peak error is the step itself and is not bounded here.
    CHECK_TEXT(f.peak[1] < 0.05, std::to_string(f.peak[1]).c_str());
    CHECK_TEXT(f.peak[2] < 0.05, std::to_string(f.peak[2]).c_str());
    // "Finally, all tracking errors in X, Y and Z directions are within 5 cm."
    for (int a = 0; a < 3; ++a) CHECK_TEXT(f.final[a] < 0.05, std::to_string(f.final[a]).c_str());
}

TEST(PaperFlights, MoveInYTracksWithinFiveCentimetresAndEndsWithinTwo) {
    const Figures f = fly("board/scenarios/paper-y.toml", "y");
    CHECK_EQUAL(2500, f.rows);
    CHECK_TEXT(f.peak[1] < 0.05, std::to_string(f.peak[1]).c_str());
    CHECK_TEXT(f.peak[2] < 0.05, std::to_string(f.peak[2]).c_str());
    for (int a = 0; a < 3; ++a) CHECK_TEXT(f.final[a] < 0.02, std::to_string(f.final[a]).c_str());
}
