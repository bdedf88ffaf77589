// What the leader reports to the ground station (firmware/leader.hpp's task
// table, slot 5): the Telemetry, with every link's counters, and the
// ParamChanged messages of a new tunables revision; and the send failures of
// each follower link that both report.
#include <algorithm>
#include <array>
#include <tuple>

#include "firmware/leader.hpp"
#include "firmware/leader_wire.hpp"
#include "firmware/reference_wire.hpp"

namespace rigidlift::firmware {

using leader_wire::kParamChangedRounds;
using leader_wire::sendEncoded;
using leader_wire::wireMode;

static_assert(kParamNameSize == link::kParamNameBytes);
static_assert(std::tuple_size_v<decltype(ParamChange{}.old_value)> == link::kParamValues);

std::uint32_t LeaderCore::followerSendFailures(int k) const noexcept {
    const std::uint64_t deferred =
        io_.peers[k] != nullptr ? io_.peers[k]->deferredSendFailures() : 0;
    return follower_send_failures_[k] +
           static_cast<std::uint32_t>(deferred);  // wraps like the others
}

void LeaderCore::sendTelemetry(hal::Nanoseconds now) noexcept {
    if (io_.ground == nullptr) return;
    link::Telemetry t;
    t.mode = wireMode(status_.mode);
    t.position = toWire(status_.position);
    t.velocity = toWire(status_.velocity);
    t.attitude = toWire(control::rollPitchYawFromRotation(status_.rotation));
    t.position_error = toWire(status_.position - status_.reference.position);
    t.follower_count = static_cast<std::uint8_t>(follower_count_);
    t.failures = status_.failures;
    t.standby_lane = status_.lane == AttitudeLane::kStandby;
    t.standby_ready = status_.standby_ready;
    const hal::Nanoseconds follower_timeout = tunables_.current().follower_timeout;
    for (int k = 0; k < follower_count_; ++k) {
        link::FollowerLinkStatus& s = t.followers[k];
        s.id = static_cast<std::uint16_t>(followers_[k].id);
        const hal::Nanoseconds age = follower_rx_[k].age(link::MessageType::kFollowerHealth, now);
        s.alive = followers_[k].heard && age <= follower_timeout;
        s.esc_fault = followers_[k].health.esc_fault;
        s.params_confirmed = followers_[k].params_confirmed;
        s.last_heard_age_ms = followers_[k].heard
                                  ? static_cast<std::uint32_t>(std::min<hal::Nanoseconds>(
                                        age / base::kNanosecondsPerMillisecond, 0xFFFFFFFEll))
                                  : link::kNeverHeardMs;
        const link::LinkCounters& c = follower_rx_[k].counters();
        s.dropped = c.dropped();
        s.unauthenticated = c.unauthenticatedTotal();
        s.follower_dropped = followers_[k].health.link_dropped;
        s.send_failures = followerSendFailures(k);
    }
    const link::LinkCounters& g = ground_rx_.counters();
    t.links.accepted = g.accepted;
    t.links.duplicates = g.duplicates;
    t.links.out_of_order = g.out_of_order;
    t.links.foreign = g.foreign;
    t.links.malformed = g.malformed;
    t.links.lost = g.lost;
    t.links.send_failures = ground_send_failures_;
    t.links.stale = g.stale;
    t.links.replayed = g.replayed;
    t.links.unauthenticated = g.unauthenticated;
    t.links.bad_mac = g.bad_mac;
    t.links.strangers = g.strangers;
    t.links.drain_bound_ticks = drain_bound_ticks_;
    std::uint64_t kernel_drops = io_.ground->kernelDrops();
    for (int k = 0; k < follower_count_; ++k)
        if (io_.peers[k] != nullptr) kernel_drops += io_.peers[k]->kernelDrops();
    t.links.kernel_drops = static_cast<std::uint32_t>(kernel_drops);  // wraps like the others
    t.timing = loop_timing_;
    t.timing.max_lateness =
        std::clamp<hal::Nanoseconds>(t.timing.max_lateness, 0, link::kMaxReportedAge);
    t.timing.tick_count = status_.ticks;
    t.param_revision = tunables_.current().revision;
    const std::size_t size =
        link::encode(t, ground_rx_.sign(stamp_.next(link::MessageType::kTelemetry, now)), buffer_);
    sendEncoded(*io_.ground, buffer_, size, ground_send_failures_);
    if (param_changes_left_ > 0) sendParamChanged(now);
}

void LeaderCore::sendParamChanged(hal::Nanoseconds now) noexcept {
    const LeaderTunables& t = tunables_.current();
    const int count = std::clamp(t.changes.count, 0, kMaxParamChanges);
    if (count == 0) {
        param_changes_left_ = 0;
        return;
    }
    const int sent = kParamChangedRounds * count - param_changes_left_;
    const ParamChange& c = t.changes.changes[static_cast<std::size_t>(sent % count)];
    --param_changes_left_;
    link::ParamChanged m;
    m.revision = t.revision;
    m.tick = tickInForce(c, tunables_tick_);
    const int width = std::clamp(c.width, 1, link::kParamValues);
    m.width = static_cast<std::uint8_t>(width);
    // NUL-padded: nothing after the name's end, whatever the source array holds.
    for (std::size_t k = 0; k < m.name.size() && c.name[k] != '\0'; ++k) m.name[k] = c.name[k];
    for (int k = 0; k < width; ++k) {
        m.old_value[k] = c.old_value[k];
        m.new_value[k] = c.new_value[k];
    }
    const std::size_t size = link::encode(
        m, ground_rx_.sign(stamp_.next(link::MessageType::kParamChanged, now)), buffer_);
    sendEncoded(*io_.ground, buffer_, size, ground_send_failures_);
}

}  // namespace rigidlift::firmware
