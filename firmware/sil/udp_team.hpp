// A team flying in the host world with every link on a real UDP socket over
// loopback (hal/linux): the leader's ground link (a UdpLink) and its links to
// the followers (one UdpTeamSocket, as rigidlift-fw's leader, each follower a
// UdpLink aimed at it). What the timing benchmarks (issue 6) run, so the leader's measured
// tick pays the real sendto/recvfrom system calls it pays on the board.
//
// The world, the devices and every firmware clock run on one lockstep clock
// that advances 1 ms per step (as in LockstepSim), so the flight is the same
// whether the steps come back to back (Google Benchmark) or on a real 1 kHz
// timer (rigidlift-rtbench). One step, in this order:
//   tickLeader():  the leader's 1 kHz tick (LeaderCore::tick), alone, so a
//                  caller can time exactly it
//   stepOthers():  every follower's tick, then the world integrates 1 ms, the
//                  clock advances 1 ms, motion capture, the operator, the
//                  ground station's tick
// The scenario's start pose, setpoints and [sim] world parameters are used;
// its events, disturbances and link models are not (the links are real).
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "control/trajectory.hpp"
#include "firmware/config/board_config.hpp"
#include "firmware/follower.hpp"
#include "firmware/ground/ground_station.hpp"
#include "firmware/leader.hpp"
#include "firmware/sil/scenario.hpp"
#include "firmware/sil/sim_world.hpp"
#include "hal/host/lockstep_clock.hpp"
#include "hal/host/offset_clock.hpp"
#include "hal/host/world.hpp"
#include "hal/linux/udp_link.hpp"
#include "hal/linux/udp_team_socket.hpp"

namespace rigidlift::firmware::sil {

// Take off to 0.6 m above the start (minimum jerk, 4 s) and hover for a day:
// the in-flight workload of the timing benchmarks, with no events.
Scenario timingHoverScenario(const std::vector<int>& vehicle_ids);

class UdpTeam {
  public:
    // Throws ConfigError for a board without a leader and std::runtime_error
    // naming the socket and the system's reason when a link cannot be opened.
    UdpTeam(const BoardConfig& board, const Scenario& scenario, std::uint64_t seed);
    ~UdpTeam();
    UdpTeam(const UdpTeam&) = delete;
    UdpTeam& operator=(const UdpTeam&) = delete;

    void tickLeader() noexcept;
    void stepOthers() noexcept;
    void step() noexcept {
        tickLeader();
        stepOthers();
    }

    // Steps until the leader has been in flying mode for `settle_s` seconds;
    // false when that has not happened within `max_s` simulated seconds or the
    // world reports a crash.
    bool flyUntilSettled(double settle_s, double max_s) noexcept;

    double time() const noexcept { return hal::toSeconds(clock_.now()); }
    const LeaderCore& leader() const noexcept { return *leader_; }
    int followerCount() const noexcept { return static_cast<int>(followers_.size()); }
    const FollowerCore& follower(int k) const noexcept { return *followers_[k]; }
    const hal::host::World& world() const noexcept { return *world_; }
    const GroundStation& groundStation() const noexcept { return *ground_; }
    // The leader's ground link, and its one socket for the followers (null
    // for a team of one).
    const hal::linux_board::UdpLink& groundLink() const noexcept { return *leader_links_[0]; }
    const hal::linux_board::UdpTeamSocket* teamSocket() const noexcept {
        return team_socket_.get();
    }
    // The far ends: [0] the ground station's socket, then each follower's.
    const hal::linux_board::UdpLink& farLink(int k) const noexcept { return *far_links_[k]; }

  private:
    const BoardConfig& board_;
    control::Trajectory trajectory_;
    hal::host::LockstepClock clock_;
    std::unique_ptr<hal::host::World> world_;
    std::unique_ptr<hal::host::SimMocap> mocap_;
    std::unique_ptr<SimMocapSource> mocap_source_;
    std::vector<std::unique_ptr<hal::host::OffsetClock>> clocks_;  // per vehicle, then ground
    SimTeamDevices devices_;           // the drivers over their bus models
    std::vector<int> follower_index_;  // team index of each follower
    void openTeamSocket(int followers);

    // Sockets: the leader's ground link, its team socket, and the far ends
    // (the ground station's first, then each follower's).
    std::vector<std::unique_ptr<hal::linux_board::UdpLink>> leader_links_;
    std::unique_ptr<hal::linux_board::UdpTeamSocket> team_socket_;
    std::vector<std::unique_ptr<hal::linux_board::UdpLink>> far_links_;
    std::unique_ptr<LeaderCore> leader_;
    std::vector<std::unique_ptr<FollowerCore>> followers_;
    std::unique_ptr<GroundStation> ground_;
    bool auto_takeoff_ = true;
    bool takeoff_sent_ = false;
    std::int64_t ticks_ = 0;
};

}  // namespace rigidlift::firmware::sil
