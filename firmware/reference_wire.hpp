// The reference and motion capture between control/'s types and the link's
// GroundToLeader: one place, so the ground station, the leader and the logs
// agree field by field.
#pragma once

#include "control/math.hpp"
#include "control/trajectory.hpp"
#include "firmware/link_protocol.hpp"

namespace rigidlift::firmware {

inline link::Vec3Wire toWire(const control::Vec3& v) noexcept {
    return {v.x(), v.y(), v.z()};
}

inline control::Vec3 fromWire(const link::Vec3Wire& v) noexcept {
    return control::Vec3(v[0], v[1], v[2]);
}

// The reference fields of a GroundToLeader.
inline void referenceToWire(const control::ReferenceSample& ref, link::GroundToLeader& g) noexcept {
    g.ref_position = toWire(ref.position);
    g.ref_velocity = toWire(ref.velocity);
    g.ref_acceleration = toWire(ref.acceleration);
    g.ref_jerk = toWire(ref.jerk);
    g.ref_yaw = ref.yaw;
    g.ref_yaw_rate = ref.yaw_rate;
}

inline control::ReferenceSample referenceFromWire(const link::GroundToLeader& g) noexcept {
    control::ReferenceSample ref;
    ref.position = fromWire(g.ref_position);
    ref.velocity = fromWire(g.ref_velocity);
    ref.acceleration = fromWire(g.ref_acceleration);
    ref.jerk = fromWire(g.ref_jerk);
    ref.yaw = g.ref_yaw;
    ref.yaw_rate = g.ref_yaw_rate;
    return ref;
}

}  // namespace rigidlift::firmware
