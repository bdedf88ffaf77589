// One table per link message (field name, payload offset, wire type, range
// rule), each row bound to the struct member it carries: the layout of every
// message written once. PROTOCOL.md's tables are checked against these row by
// row (tests/firmware/test_link_layout.cpp); link_layout.hpp derives sizes
// and checks from them, and link_protocol.cpp's encoder and decoder walk them.
#pragma once

#include "firmware/link_field_spec.hpp"
#include "firmware/link_protocol.hpp"
#include "firmware/modes.hpp"

namespace rigidlift::firmware::link::layout {

// PROTOCOL.md, "Header". No range rules: the acceptance rules check magic,
// version, flags, type and length, each with its own DecodeStatus.
template <>
struct Layout<Header> {
    static constexpr std::string_view kName = "Header";
    template <class V, class M>
    static constexpr void fields(V& v, M& m) {
        v(u32("magic", 0), m.magic);
        v(u8("version", 4), m.version);
        v(u8("type", 5), m.type);
        v(u8("flags", 6), m.flags);
        v(u8("auth_tag_length", 7), m.auth_tag_length);
        v(u16("sender_id", 8), m.sender_id);
        v(u16("payload_length", 10), m.payload_length);
        v(u32("sequence", 12), m.sequence);
        v(u64("team_hash", 16), m.team_hash);
        v(i64("timestamp", 24), m.timestamp);
    }
};

// PROTOCOL.md, "Auth fields": after the payload, before the MAC. No range
// rules: session 0 is judged by the acceptance rules (unauthenticated), and
// the echo is judged by the receiver (link_receiver.hpp, freshness).
template <>
struct Layout<AuthFields> {
    static constexpr std::string_view kName = "AuthFields";
    template <class V, class M>
    static constexpr void fields(V& v, M& m) {
        v(u64("session", 0), m.session);
        v(u64("echo_session", 8), m.echo_session);
        v(i64("echo_timestamp", 16), m.echo_timestamp);
    }
};

// PROTOCOL.md, "GroundToLeader (type 1)".
template <>
struct Layout<GroundToLeader> {
    static constexpr std::string_view kName = "GroundToLeader";
    static constexpr MessageType kType = MessageType::kGroundToLeader;
    template <class V, class M>
    static constexpr void fields(V& v, M& m) {
        v(vec3("mocap_position", 0), m.mocap_position);
        v(f64("mocap_yaw", 24), m.mocap_yaw);
        v(i64("mocap_age", 32, between(0, kMaxMocapAge)), m.mocap_age);
        v(vec3("ref_position", 40), m.ref_position);
        v(vec3("ref_velocity", 64), m.ref_velocity);
        v(vec3("ref_acceleration", 88), m.ref_acceleration);
        v(vec3("ref_jerk", 112), m.ref_jerk);
        v(f64("ref_yaw", 136), m.ref_yaw);
        v(f64("ref_yaw_rate", 144), m.ref_yaw_rate);
        v(boolean("mocap_valid", 152), m.mocap_valid);
    }
};

// PROTOCOL.md, "GroundCommand (type 2)": kNone is never sent.
template <>
struct Layout<GroundCommand> {
    static constexpr std::string_view kName = "GroundCommand";
    static constexpr MessageType kType = MessageType::kGroundCommand;
    template <class V, class M>
    static constexpr void fields(V& v, M& m) {
        v(u32("command_sequence", 0), m.command_sequence);
        v(u8("command", 4, enumCodes(kFirstWireCommand, kLastWireCommand)), m.command);
    }
};

// PROTOCOL.md, "FollowerCommand (type 3)": u_i = [f, tau_x, tau_y, tau_z] (eq. 27).
template <>
struct Layout<FollowerCommand> {
    static constexpr std::string_view kName = "FollowerCommand";
    static constexpr MessageType kType = MessageType::kFollowerCommand;
    template <class V, class M>
    static constexpr void fields(V& v, M& m) {
        v(u16("target_id", 0, atLeast(1)), m.target_id);  // 0 is the ground station
        v(mode("leader_mode", 2), m.leader_mode);
        v(flag("motors_enabled", 3, 0), m.motors_enabled);
        v(flag("kill", 3, 1), m.kill);
        v(f32("f", 4), m.u[0]);
        v(f32("tau_x", 8), m.u[1]);
        v(f32("tau_y", 12), m.u[2]);
        v(f32("tau_z", 16), m.u[3]);
    }
};

// PROTOCOL.md, "FollowerHealth (type 4)".
template <>
struct Layout<FollowerHealth> {
    static constexpr std::string_view kName = "FollowerHealth";
    static constexpr MessageType kType = MessageType::kFollowerHealth;
    template <class V, class M>
    static constexpr void fields(V& v, M& m) {
        v(mode("mode", 0), m.mode);
        v(u8("protocol_version", 1, atLeast(1)), m.protocol_version);
        v(flag("imu_healthy", 2, 0), m.imu_healthy);
        v(flag("mixer_saturated", 2, 1), m.mixer_saturated);
        v(u8("esc_fault", 3, enumCodes(hal::EscFault::kNone, hal::kLastEscFault)), m.esc_fault);
        v(u32("last_command_sequence", 4), m.last_command_sequence);
        v(u32("commands_received", 8), m.commands_received);
        v(i64("command_age", 12, between(kNoCommandYet, kMaxReportedAge)), m.command_age);
        v(u32("params_revision", 20), m.params_revision);
        v(u32("link_dropped", 24), m.link_dropped);
        v(u32("link_unauthenticated", 28), m.link_unauthenticated);
        v(u32("send_failures", 32), m.send_failures);
        v(u8("esc_rotor", 36, between(0, 4)), m.esc_rotor);
    }
};

// PROTOCOL.md, "FollowerLinkStatus": one slot of Telemetry's follower table.
template <>
struct Layout<FollowerLinkStatus> {
    static constexpr std::string_view kName = "FollowerLinkStatus";
    template <class V, class M>
    static constexpr void fields(V& v, M& m) {
        v(u16("id", 0, atLeast(1)), m.id);
        v(flag("alive", 2, 0), m.alive);
        v(flag("params_confirmed", 2, 1), m.params_confirmed);
        v(u8("esc_fault", 3, enumCodes(hal::EscFault::kNone, hal::kLastEscFault)), m.esc_fault);
        v(u32("last_heard_age_ms", 4), m.last_heard_age_ms);
        v(u32("dropped", 8), m.dropped);
        v(u32("unauthenticated", 12), m.unauthenticated);
        v(u32("follower_dropped", 16), m.follower_dropped);
        v(u32("send_failures", 20), m.send_failures);
    }
};

// PROTOCOL.md, "Telemetry (type 5)".
template <>
struct Layout<Telemetry> {
    static constexpr std::string_view kName = "Telemetry";
    static constexpr MessageType kType = MessageType::kTelemetry;
    template <class V, class M>
    static constexpr void fields(V& v, M& m) {
        v(vec3("position", 0), m.position);
        v(vec3("velocity", 24), m.velocity);
        v(vec3("attitude", 48), m.attitude);
        v(vec3("position_error", 72), m.position_error);
        v(u64("tick_count", 96), m.timing.tick_count);
        v(i64("max_lateness", 104, between(0, kMaxReportedAge)), m.timing.max_lateness);
        v(u32("deadline_misses", 112), m.timing.deadline_misses);
        v(u32("accepted", 116), m.links.accepted);
        v(u32("duplicates", 120), m.links.duplicates);
        v(u32("out_of_order", 124), m.links.out_of_order);
        v(u32("foreign", 128), m.links.foreign);
        v(u32("malformed", 132), m.links.malformed);
        v(u32("lost", 136), m.links.lost);
        v(u32("send_failures", 140), m.links.send_failures);
        v(u32("drain_bound_ticks", 144), m.links.drain_bound_ticks);
        v(u32("kernel_drops", 148), m.links.kernel_drops);
        v(mode("mode", 152), m.mode);
        v(u8("follower_count", 153, between(0, kMaxFollowers)), m.follower_count);
        v(u8("failures", 154, between(0, kAllFailureBits)), m.failures);
        v(flag("standby_lane", 155, 0), m.standby_lane);
        v(flag("standby_ready", 155, 1), m.standby_ready);
        v(slots("followers", 156, kMaxFollowers, 24, "follower_count"), m.followers,
          m.follower_count);
        v(u32("param_revision", 348), m.param_revision);
        v(u32("stale", 352), m.links.stale);
        v(u32("replayed", 356), m.links.replayed);
        v(u32("unauthenticated", 360), m.links.unauthenticated);
        v(u32("bad_mac", 364), m.links.bad_mac);
        v(u32("strangers", 368), m.links.strangers);
    }
};

// PROTOCOL.md, "FollowerParams (type 6)": the parameters a follower runs on
// that may change at run time, pushed by the leader.
template <>
struct Layout<FollowerParams> {
    static constexpr std::string_view kName = "FollowerParams";
    static constexpr MessageType kType = MessageType::kFollowerParams;
    template <class V, class M>
    static constexpr void fields(V& v, M& m) {
        v(u16("target_id", 0, atLeast(1)), m.target_id);
        v(u32("revision", 2, atLeast(1)), m.revision);  // 0 is a follower's own boot values
        v(i64("command_timeout", 6, between(1, kMaxPushedTimeout)), m.command_timeout);
        v(f64("command_hold", 14, positive()), m.command_hold);
        v(f64("idle_command", 22, realBetween(0.0, kMaxIdleCommand)), m.idle_command);
    }
};

// PROTOCOL.md, "ParamChanged (type 7)": one accepted parameter change.
template <>
struct Layout<ParamChanged> {
    static constexpr std::string_view kName = "ParamChanged";
    static constexpr MessageType kType = MessageType::kParamChanged;
    template <class V, class M>
    static constexpr void fields(V& v, M& m) {
        v(u32("revision", 0, atLeast(1)), m.revision);
        v(u64("tick", 4), m.tick);
        v(u8("width", 12, between(1, kParamValues)), m.width);
        v(chars("name", 13, kParamNameBytes), m.name);
        v(vec4("old_value", 45), m.old_value);
        v(vec4("new_value", 77), m.new_value);
    }
};

// PROTOCOL.md, "FollowerInertial (type 8)": a follower's IMU sample in its own
// body frame, for the leader's standby attitude lane.
template <>
struct Layout<FollowerInertial> {
    static constexpr std::string_view kName = "FollowerInertial";
    static constexpr MessageType kType = MessageType::kFollowerInertial;
    template <class V, class M>
    static constexpr void fields(V& v, M& m) {
        constexpr RealRange kRate = realBetween(-kMaxInertialRate, kMaxInertialRate);
        constexpr RealRange kForce = realBetween(-kMaxInertialForce, kMaxInertialForce);
        v(f32("gyro_x", 0, kRate), m.gyro[0]);
        v(f32("gyro_y", 4, kRate), m.gyro[1]);
        v(f32("gyro_z", 8, kRate), m.gyro[2]);
        v(f32("accel_x", 12, kForce), m.accel[0]);
        v(f32("accel_y", 16, kForce), m.accel[1]);
        v(f32("accel_z", 20, kForce), m.accel[2]);
        v(i64("sample_age", 24, between(0, kMaxInertialAge)), m.sample_age);
        v(u32("sample_sequence", 32), m.sample_sequence);
        v(flag("imu_healthy", 36, 0), m.imu_healthy);
    }
};

// The messages in type-code order; Message (link_protocol.hpp) lists the same.
template <class... T>
struct TypeList {};
using Messages = TypeList<GroundToLeader, GroundCommand, FollowerCommand, FollowerHealth, Telemetry,
                          FollowerParams, ParamChanged, FollowerInertial>;

}  // namespace rigidlift::firmware::link::layout
