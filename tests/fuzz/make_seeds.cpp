// Writes the seed corpora of the binary fuzz targets from the encoders' own
// valid messages (tests/fuzz/NAME/corpus/seed-*): every link message type
// (and the older protocol versions' layouts, which must be refused), every
// world-wire frame, DroneCAN transfers of every accepted type in the
// dronecan target's frame format, and a small world.csv / flight.csv pair.
// Run by hand after a layout change:  fuzz_make_seeds tests/fuzz
#include <array>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <string>
#include <vector>

#include "drivers/dronecan/messages.hpp"
#include "drivers/dronecan/transport.hpp"
#include "firmware/config/board_config.hpp"
#include "firmware/crc32c.hpp"
#include "firmware/link_protocol.hpp"
#include "firmware/sil/lockstep_sim.hpp"
#include "fuzz_link_keys.hpp"
#include "hal/host/world_wire.hpp"

namespace lp = rigidlift::firmware::link;
namespace wire = rigidlift::hal::host::wire;
namespace can = rigidlift::drivers::dronecan;
using Bytes = std::vector<std::uint8_t>;

namespace {

std::string g_root;

void put(const std::string& target, const std::string& name, const Bytes& bytes) {
    const std::string path = g_root + "/" + target + "/corpus/seed-" + name;
    std::ofstream out(path, std::ios::binary);
    out.write(reinterpret_cast<const char*>(bytes.data()),
              static_cast<std::streamsize>(bytes.size()));
    if (!out) std::fprintf(stderr, "make_seeds: cannot write %s\n", path.c_str());
}

// Signed for the fuzz target's receiver, fresh at its receive time.
template <class M>
Bytes linkMessage(const M& m, lp::MessageType type, std::uint16_t sender) {
    using namespace rigidlift::fuzz;
    lp::SendHeader h{sender, 7, kLinkTeamHash, 123'456'789};
    const lp::MacKey key = linkKeyFrom(sender);
    h.key = &key;
    h.auth = {kSenderSession, kReceiverSession, kReceiveTime - 1'000'000};
    std::array<std::uint8_t, lp::kMaxDatagramSize> out{};
    const std::size_t n = lp::encode(m, h, out);
    if (n == 0) std::fprintf(stderr, "make_seeds: link type %d did not encode\n", int(type));
    return Bytes(out.begin(), out.begin() + n);
}

// The same message as an older protocol version would carry it: the version
// byte (offset 4) changed and the CRC made right again, so that only the
// version check can refuse it.
Bytes asVersion(Bytes d, std::uint8_t version, std::size_t payload_delta) {
    d[4] = version;
    if (payload_delta > 0) {
        // The older, shorter payload: the length field (offset 10) and the datagram shrink.
        const std::uint16_t length =
            static_cast<std::uint16_t>(d[10] | (d[11] << 8)) - payload_delta;
        d[10] = static_cast<std::uint8_t>(length & 0xFF);
        d[11] = static_cast<std::uint8_t>(length >> 8);
        d.erase(d.end() - 4 - static_cast<std::ptrdiff_t>(payload_delta), d.end() - 4);
    }
    const std::uint32_t crc = rigidlift::firmware::crc32c(std::span(d.data(), d.size() - 4));
    for (int k = 0; k < 4; ++k) d[d.size() - 4 + k] = static_cast<std::uint8_t>(crc >> (8 * k));
    return d;
}

void linkSeeds() {
    lp::GroundToLeader g;
    g.mocap_position = {0.1, -0.2, 0.8};
    g.mocap_yaw = 0.3;
    g.mocap_age = 2'000'000;
    g.mocap_valid = true;
    g.ref_position = {0.0, 0.0, 1.0};
    g.ref_velocity = {0.1, 0.0, 0.0};
    put("link_datagram", "ground_to_leader", linkMessage(g, lp::MessageType::kGroundToLeader, 0));
    lp::GroundCommand c;
    c.command_sequence = 3;
    c.command = lp::Command::kTakeoff;
    put("link_datagram", "ground_command", linkMessage(c, lp::MessageType::kGroundCommand, 0));
    lp::FollowerCommand f;
    f.target_id = 2;
    f.u = {9.5, 0.01, -0.02, 0.001};
    f.leader_mode = lp::Mode::kFlying;
    f.motors_enabled = true;
    const Bytes command = linkMessage(f, lp::MessageType::kFollowerCommand, 1);
    put("link_datagram", "follower_command", command);
    lp::FollowerHealth h;
    h.mode = lp::Mode::kFlying;
    h.imu_healthy = true;
    h.last_command_sequence = 99;
    h.commands_received = 100;
    h.command_age = 1'000'000;
    h.params_revision = 2;
    const Bytes health = linkMessage(h, lp::MessageType::kFollowerHealth, 1);
    put("link_datagram", "follower_health", health);
    lp::Telemetry t;
    t.mode = lp::Mode::kFlying;
    t.position = {0.0, 0.1, 1.0};
    t.follower_count = 1;
    t.followers[0].id = 2;
    t.followers[0].alive = true;
    t.followers[0].last_heard_age_ms = 3;
    t.timing.tick_count = 5000;
    t.param_revision = 1;
    const Bytes telemetry = linkMessage(t, lp::MessageType::kTelemetry, 1);
    put("link_datagram", "telemetry", telemetry);
    lp::FollowerParams p;
    p.target_id = 2;
    p.revision = 2;
    p.command_timeout = 50'000'000;
    p.command_hold = 0.5;
    p.idle_command = 0.1;
    put("link_datagram", "follower_params", linkMessage(p, lp::MessageType::kFollowerParams, 1));
    lp::ParamChanged pc;
    pc.revision = 2;
    pc.tick = 4000;
    pc.width = 3;
    std::memcpy(pc.name.data(), "control.kp", 10);
    pc.old_value = {6.9, 5.56, 35.0, 0.0};
    pc.new_value = {7.0, 5.56, 35.0, 0.0};
    put("link_datagram", "param_changed", linkMessage(pc, lp::MessageType::kParamChanged, 1));
    lp::FollowerInertial fi;
    fi.gyro = {0.01, -0.02, 0.3};
    fi.accel = {0.1, -0.2, 9.8};
    fi.sample_age = 400'000;
    fi.sample_sequence = 1234;
    fi.imu_healthy = true;
    put("link_datagram", "follower_inertial",
        linkMessage(fi, lp::MessageType::kFollowerInertial, 1));
    // The older layouts (PROTOCOL.md's version history): v3 FollowerHealth
    // without params_revision (20 bytes), v3 Telemetry (220), v1 Telemetry
    // (212), and a v2 FollowerCommand of today's size.
    put("link_datagram", "v3_follower_health", asVersion(health, 3, 37 - 20));
    put("link_datagram", "v3_telemetry", asVersion(telemetry, 3, 4));
    put("link_datagram", "v1_telemetry", asVersion(telemetry, 1, 12));
    put("link_datagram", "v2_follower_command", asVersion(command, 2, 0));
    put("link_datagram", "v4_follower_command", asVersion(command, 4, 0));  // unauthenticated
    put("link_datagram", "v5_follower_command", asVersion(command, 5, 0));  // no FollowerInertial
    put("link_datagram", "v6_follower_health", asVersion(health, 6, 1));    // without esc_rotor
}

template <class F>
Bytes wireFrame(const F& m) {
    std::array<std::uint8_t, wire::kMaxSize> out{};
    const std::size_t n = wire::encode(m, out);
    return Bytes(out.begin(), out.begin() + n);
}

void wireSeeds() {
    wire::ImuFrame imu;
    imu.slot = 1;
    imu.world_time = 1'000'000;
    imu.accel = {0.0, 0.0, 9.81};
    imu.gyro_bias = 0.001;
    imu.gyro_noise_density = 1.2e-4;
    imu.accel_noise_density = 1.8e-3;
    imu.noise_seed = 42;
    put("world_wire", "imu", wireFrame(imu));
    wire::MotorFrame m;
    m.slot = 2;
    m.armed = true;
    m.commands = {0.4, 0.41, 0.39, 0.4};
    put("world_wire", "motors", wireFrame(m));
    wire::MocapFrame mc;
    mc.world_time = 10'000'000;
    mc.position = {0.0, 0.0, 0.5};
    mc.true_position = {0.0, 0.0, 0.5};
    put("world_wire", "mocap", wireFrame(mc));
    put("world_wire", "start", wireFrame(wire::StartFrame{}));
}

// A transfer as the dronecan target reads frames: u32 id, u8 size, data, u8 step.
Bytes canTransfer(int type, std::uint64_t signature, const std::uint8_t* payload, std::size_t size,
                  int node, int tid) {
    std::array<rigidlift::hal::CanFrame, 8> frames{};
    const int n = can::encodeTransfer(can::composeMessageId(can::kPriorityHigh, type, node),
                                      signature, payload, size, tid, frames.data(), 8);
    Bytes out;
    for (int k = 0; k < n; ++k) {
        for (int b = 0; b < 4; ++b)
            out.push_back(static_cast<std::uint8_t>(frames[k].id >> (8 * b)));
        out.push_back(frames[k].size);
        out.insert(out.end(), frames[k].data.begin(), frames[k].data.begin() + frames[k].size);
        out.push_back(0);
    }
    return out;
}

void canSeeds() {
    std::array<std::uint8_t, 64> p{};
    const int values[4] = {0, 4000, 8191, -8192};
    std::size_t n = can::encodeRawCommand(values, 4, p.data());
    put("dronecan", "raw_command",
        canTransfer(can::kRawCommandId, can::kRawCommandSignature, p.data(), n, 10, 0));
    can::EscStatus s;
    s.error_count = 1;
    s.voltage = 16.2f;
    s.current = 3.5f;
    s.temperature = 300.0f;
    s.rpm = 9000;
    s.power_rating_pct = 40;
    s.esc_index = 2;
    n = can::encodeEscStatus(s, p.data());
    Bytes two = canTransfer(can::kEscStatusId, can::kEscStatusSignature, p.data(), n, 21, 5);
    const Bytes next = canTransfer(can::kEscStatusId, can::kEscStatusSignature, p.data(), n, 21, 6);
    two.insert(two.end(), next.begin(), next.end());
    put("dronecan", "esc_status_twice", two);
    can::NodeStatus ns;
    ns.uptime_sec = 100;
    ns.health = 1;
    ns.mode = 0;
    n = can::encodeNodeStatus(ns, p.data());
    put("dronecan", "node_status",
        canTransfer(can::kNodeStatusId, can::kNodeStatusSignature, p.data(), n, 21, 31));
    n = can::encodeArmingStatus(can::kArmingFullyArmed, p.data());
    put("dronecan", "arming_status",
        canTransfer(can::kArmingStatusId, can::kArmingStatusSignature, p.data(), n, 10, 1));
}

void mergeSeeds() {
    const auto board =
        rigidlift::firmware::loadBoardConfig(g_root + "/../../board/qdrone-pair.toml");
    std::string world = "clock_ns,t,x,y,z,vx,vy,vz,roll,pitch,yaw,crashed\n";
    for (int k = 0; k < 4; ++k) {
        world += std::to_string(1'000'000'000 + 2'000'000 * k) + "," +
                 std::to_string(0.001 + 0.002 * k) + ",0,0," + std::to_string(0.1 * k) +
                 ",0,0,0,0,0,0,0\n";
    }
    std::vector<std::string> columns = rigidlift::firmware::sil::logColumns(board);
    columns.push_back("clock_ns");
    std::string flight;
    for (std::size_t k = 0; k < columns.size(); ++k) flight += (k ? "," : "") + columns[k];
    flight += "\n";
    for (int r = 0; r < 2; ++r) {
        for (std::size_t k = 0; k < columns.size(); ++k) {
            std::string v = "0";
            if (columns[k] == "mode") v = "flying";
            if (columns[k] == "clock_ns") v = std::to_string(1'001'000'000 + 2'000'000 * r);
            flight += (k ? "," : "") + v;
        }
        flight += "\n";
    }
    Bytes all(world.begin(), world.end());
    all.push_back(0);
    all.insert(all.end(), flight.begin(), flight.end());
    put("log_merge", "pair", all);
    all.resize(all.size() - 5);  // torn: the last row cut short
    put("log_merge", "pair_torn", all);
}

}  // namespace

int main(int argc, char** argv) {
    if (argc != 2) {
        std::fprintf(stderr, "usage: fuzz_make_seeds TESTS_FUZZ_DIR\n");
        return 2;
    }
    g_root = argv[1];
    linkSeeds();
    wireSeeds();
    canSeeds();
    mergeSeeds();
    return 0;
}
