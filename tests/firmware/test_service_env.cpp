// What the board's service reads from the team file before the firmware starts
// (firmware/config/service_env.hpp, rigidlift-prestart): the provisioned
// vehicle-id file, and the settings it applies, written out here from the
// team file's own text.
#include <cstdio>
#include <fstream>
#include <string>
#include <unistd.h>

#include "board_text.hpp"
#include "firmware/config/board_config.hpp"
#include "firmware/config/config_error.hpp"
#include "firmware/config/service_env.hpp"

#include <CppUTest/TestHarness.h>

using namespace rigidlift;
using namespace rigidlift::firmware;

namespace {

// A real file in a private temporary directory.
class IdFile {
  public:
    explicit IdFile(const std::string& text) {
        char dir[] = "/tmp/rigidlift-vehicle-XXXXXX";
        dir_ = ::mkdtemp(dir);
        path_ = dir_ + "/vehicle";
        std::ofstream(path_) << text;
    }
    ~IdFile() {
        std::remove(path_.c_str());
        ::rmdir(dir_.c_str());
    }
    const std::string& path() const { return path_; }

  private:
    std::string dir_;
    std::string path_;
};

std::string idError(const std::string& path) {
    try {
        readVehicleIdFile(path);
    } catch (const ConfigError& e) {
        return e.what();
    }
    return "";
}

}  // namespace

TEST_GROUP(VehicleIdFile){};

TEST(VehicleIdFile, ReadsOneIntegerWithItsNewline) {
    LONGS_EQUAL(2, readVehicleIdFile(IdFile("2\n").path()));
    LONGS_EQUAL(65535, readVehicleIdFile(IdFile(" 65535 \n").path()));
}

TEST(VehicleIdFile, RefusesAnythingElseNamingTheFile) {
    for (const char* text : {"", "leader\n", "1 2\n", "0\n", "65536\n", "-3\n", "1.5\n"}) {
        const IdFile file(text);
        const std::string e = idError(file.path());
        CHECK_TEXT(e.find(file.path()) != std::string::npos, e.c_str());
        CHECK_TEXT(e.find("one integer 1..65535") != std::string::npos, e.c_str());
    }
    const std::string missing = idError("/nonexistent/rigidlift/vehicle");
    CHECK_TEXT(missing.find("/nonexistent/rigidlift/vehicle") != std::string::npos &&
                   missing.find("cannot open") != std::string::npos,
               missing.c_str());
}

TEST_GROUP(ServiceEnvironment){};

TEST(ServiceEnvironment, NamesTheVehiclesRoleAndTheTeamFilesEscBusAndRealtimeSettings) {
    const BoardConfig config = parseBoardConfig(
        std::string(test::kValidBoard) +
            "\n[esc]\ninterface = \"can1\"\nbitrate = 500000\nrestart_ms = 250\n"
            "[realtime]\npriority = 70\ncpu = 3\n[timeouts]\nshutdown_landing = 12.2\n",
        "unit.toml");
    STRCMP_EQUAL(
        "RIGIDLIFT_VEHICLE=2\nRIGIDLIFT_ROLE=follower\nRIGIDLIFT_CAN_INTERFACE=can1\n"
        "RIGIDLIFT_CAN_BITRATE=500000\nRIGIDLIFT_CAN_RESTART_MS=250\nRIGIDLIFT_RT_PRIORITY=70\n"
        "RIGIDLIFT_RT_CPU=3\nRIGIDLIFT_SHUTDOWN_LANDING_S=13\n",
        serviceEnvironment(config, 2).c_str());
    CHECK(serviceEnvironment(config, 1).find("RIGIDLIFT_ROLE=leader\n") != std::string::npos);
}

TEST(ServiceEnvironment, RefusesAVehicleNotInTheTeam) {
    const BoardConfig config = parseBoardConfig(test::kValidBoard, "unit.toml");
    try {
        serviceEnvironment(config, 9);
        FAIL("vehicle 9 accepted");
    } catch (const ConfigError& e) {
        STRCMP_CONTAINS("no vehicle with id 9", e.what());
    }
}

TEST(ServiceEnvironment, RefusesAnInterfaceNameAShellWouldReadAsCode) {
    const BoardConfig config = parseBoardConfig(
        std::string(test::kValidBoard) + "\n[esc]\ninterface = \"can0;reboot\"\n", "unit.toml");
    try {
        serviceEnvironment(config, 1);
        FAIL("a shell metacharacter passed");
    } catch (const ConfigError& e) {
        STRCMP_CONTAINS("esc.interface", e.what());
    }
}
