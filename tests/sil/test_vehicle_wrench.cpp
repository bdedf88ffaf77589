// Frame check from the mixer to the world: a u_i = [f, tau] commanded to
// vehicle i through its own mixer must produce exactly A_i u_i (eq. 6) in the
// world, for mountings with roll, pitch and yaw. This ties the firmware's
// board-to-mixer mapping (control_setup) to the simulator's board-to-world
// mapping (rotorGeometry) and to the world's rotor model (precomputeRotor).
#include <cmath>

#include "control/mixer.hpp"
#include "control/team_model.hpp"
#include "firmware/config/role_params.hpp"
#include "hal/host/world.hpp"
#include "sim_run.hpp"

#include <CppUTest/TestHarness.h>

using namespace rigidlift;
using namespace rigidlift::firmware;
using control::Vec3;
using control::Vec4;

namespace {

// Largest deviation of the world's rotor wrench from A_i u_i over a set of
// inputs, each applied to one vehicle alone with every other vehicle idle.
double worstWrenchError(const BoardConfig& board) {
    hal::host::SimParams p;
    p.mass_error = 0.0;
    p.com_error = 0.0;
    p.mounting_error = 0.0;
    const control::TeamDescription truth = hal::host::trueTeam(board.team, p, 1);
    hal::host::World world(truth, p, Vec3::Zero(), 0.0);
    const hal::host::RotorGeometry geometry = sil::rotorGeometry(board.rotors);
    for (int i = 0; i < board.vehicle_count; ++i) world.setRotorGeometry(i, geometry);

    const LeaderParams setup = makeLeaderParams(board);
    const Vec4 inputs[] = {Vec4(12.0, 0.0, 0.0, 0.0), Vec4(12.0, 0.3, 0.0, 0.0),
                           Vec4(12.0, 0.0, 0.3, 0.0), Vec4(12.0, 0.0, 0.0, 0.1),
                           Vec4(10.0, -0.2, 0.25, -0.08)};
    double worst = 0.0;
    for (int i = 0; i < board.vehicle_count; ++i) {
        for (const Vec4& u : inputs) {
            control::Mixer mixer(setup.mixer);
            CHECK(mixer.paramsValid());
            const control::MixerOutput out = mixer.step(control::MixerInput{u});
            CHECK_FALSE(out.saturated);
            CHECK(((out.achieved - u).cwiseAbs().maxCoeff() < 1e-9));
            hal::RotorCommands commands{};
            for (int k = 0; k < 4; ++k) commands[k] = out.command(k);
            for (int j = 0; j < board.vehicle_count; ++j)
                world.setRotorCommands(j, hal::RotorCommands{}, false);
            world.setRotorCommands(i, commands, true);
            world.settleMotors();
            Vec3 force, torque;
            world.rotorWrench(force, torque);
            control::Wrench expected = setup.control.model.effectiveness.block<6, 4>(0, 4 * i) * u;
            control::Wrench got;
            got << force, torque;
            worst = std::max(worst, (got - expected).cwiseAbs().maxCoeff());
        }
    }
    return worst;
}

}  // namespace

TEST_GROUP(VehicleWrench){};

TEST(VehicleWrench, PairProducesAiUi) {
    const BoardConfig b = loadBoardConfig(test::source("board/qdrone-pair-tuned.toml"));
    DOUBLES_EQUAL(0.0, worstWrenchError(b), 1e-9);
}

TEST(VehicleWrench, TiltedYawedTriangleProducesAiUi) {
    // Mountings yawed 90, -150 and -30 deg and pitched 0.15 rad.
    const BoardConfig b = loadBoardConfig(test::source("board/triangle-3.toml"));
    DOUBLES_EQUAL(0.0, worstWrenchError(b), 1e-9);
}
