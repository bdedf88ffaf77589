#include "firmware/sil/udp_team.hpp"

#include <stdexcept>

#include "firmware/link_protocol.hpp"

#include "base/rates.hpp"
#include "firmware/config/role_params.hpp"
#include "firmware/sil/lockstep_sim.hpp"
#include "firmware/sil/sim_credentials.hpp"

namespace rigidlift::firmware::sil {
namespace {

using hal::Nanoseconds;
using hal::linux_board::UdpLink;

static_assert(hal::linux_board::UdpTeamSocket::kSlotBytes >= link::kMaxDatagramSize);
static_assert(UdpLink::kSlotBytes >= link::kMaxDatagramSize);

}  // namespace

Scenario timingHoverScenario(const std::vector<int>& vehicle_ids) {
    return parseScenario(R"(schema = 1
name = "timing-hover"
duration = 86400.0
seed = 1
[start]
position = [0.0, 0.0, 0.0]
yaw = 0.0
[[setpoint]]
t = 4.0
position = [0.0, 0.0, 0.6]
yaw = 0.0
shape = "minjerk"
)",
                         "timing-hover (built in)", vehicle_ids);
}

UdpTeam::UdpTeam(const BoardConfig& board, const Scenario& scenario, std::uint64_t seed)
    : board_(board),
      trajectory_(scenario::scenarioTrajectory(scenario, board.reference.corner_blend)),
      auto_takeoff_(scenario.auto_takeoff) {
    const hal::host::SimParams& p = scenario.sim;
    const int n = board.vehicle_count;
    const int leader_index = board.leader_index;

    // The same world as the lockstep run for this seed.
    world_ = makeWorld(board, scenario, seed);
    mocap_ = makeMocap(*world_, clock_, board, scenario, seed);
    mocap_source_ = std::make_unique<SimMocapSource>(*mocap_, kGroundClockOffset);

    devices_ = makeTeamDevices(*world_, clock_, board, p, seed);
    clocks_ = std::move(devices_.clocks);

    // Links: the ground link, a pair of UdpLinks; the followers' links, the
    // leader's one team socket (as rigidlift-fw's leader) and each
    // follower's own UdpLink aimed at it.
    {
        std::string error;
        hal::linux_board::UdpLinkPair pair = hal::linux_board::openUdpLinkPair("127.0.0.1", error);
        if (!pair.a) throw std::runtime_error("UdpTeam: loopback ground link: " + error);
        leader_links_.push_back(std::make_unique<UdpLink>(std::move(*pair.a)));
        far_links_.push_back(std::make_unique<UdpLink>(std::move(*pair.b)));
    }
    if (n > 1) openTeamSocket(n - 1);
    VehicleIo leader_io;
    leader_io.clock = clocks_[leader_index].get();
    leader_io.imu = &devices_.devices[leader_index]->imu();
    leader_io.motors = &devices_.devices[leader_index]->motors();
    leader_io.ground = leader_links_[0].get();
    for (int k = 1; k < n; ++k) leader_io.peers[k - 1] = &team_socket_->link(k - 1);
    leader_io.peer_batch = team_socket_.get();
    // A throw-away random key for this team, each role its own session.
    const SimCredentials credentials = randomCredentials();
    LeaderParams leader_params = makeLeaderParams(board);
    leader_params.team.credentials = credentials.vehicle(leader_index);
    leader_ = std::make_unique<LeaderCore>(leader_params, leader_io);

    int slot = 1;
    for (int i = 0; i < n; ++i) {
        if (i == leader_index) continue;
        VehicleIo io;
        io.clock = clocks_[i].get();
        io.imu = &devices_.devices[i]->imu();
        io.motors = &devices_.devices[i]->motors();
        follower_index_.push_back(i);
        io.peers[0] = far_links_[slot].get();
        FollowerParams follower_params = makeFollowerParams(board, board.vehicles[i].id);
        follower_params.team.credentials = credentials.vehicle(i);
        followers_.push_back(std::make_unique<FollowerCore>(follower_params, io));
        ++slot;
    }
    const hal::host::OffsetClock& ground_clock = *clocks_.back();
    ground_ =
        std::make_unique<GroundStation>(board, trajectory_, *far_links_[0], ground_clock,
                                        *mocap_source_, ground_clock.now(), credentials.ground());
    // Section 4: the ground station starts streaming at t = 0 and asks to arm.
    ground_->command(link::Command::kArm);
}

UdpTeam::~UdpTeam() = default;

void UdpTeam::openTeamSocket(int followers) {
    // The followers bind free ports first; the leader's socket binds a free
    // port with them as its peers; then each follower re-opens its port
    // aimed at the leader's. Another process may take a follower's port in
    // between: retry a few times (as openUdpLinkPair).
    std::string error;
    for (int attempt = 0; attempt < 8; ++attempt) {
        std::vector<int> ports;
        std::vector<std::string> peers;
        {
            std::vector<UdpLink> probes;
            for (int k = 0; k < followers; ++k) {
                std::optional<UdpLink> probe = UdpLink::open("127.0.0.1:0", "127.0.0.1:9", error);
                if (!probe) throw std::runtime_error("UdpTeam: follower socket: " + error);
                ports.push_back(probe->localPort());
                peers.push_back("127.0.0.1:" + std::to_string(ports.back()));
                probes.push_back(std::move(*probe));
            }
            team_socket_ = hal::linux_board::UdpTeamSocket::open("127.0.0.1:0", peers, error);
            if (!team_socket_) throw std::runtime_error("UdpTeam: team socket: " + error);
        }
        const std::string leader = "127.0.0.1:" + std::to_string(team_socket_->localPort());
        std::vector<std::unique_ptr<UdpLink>> ends;
        for (int k = 0; k < followers; ++k) {
            std::optional<UdpLink> end = UdpLink::open(peers[k], leader, error);
            if (!end) break;
            ends.push_back(std::make_unique<UdpLink>(std::move(*end)));
        }
        if (static_cast<int>(ends.size()) != followers) continue;
        for (auto& e : ends) far_links_.push_back(std::move(e));
        return;
    }
    throw std::runtime_error("UdpTeam: the followers' loopback links (8 attempts): " + error);
}

void UdpTeam::tickLeader() noexcept {
    leader_->tick();
}

void UdpTeam::stepOthers() noexcept {
    // The leader's devices after its (timed) tick, then each follower's tick
    // and devices, as LockstepSim orders them.
    const int leader_index = board_.leader_index;
    devices_.devices[leader_index]->afterTick(clocks_[leader_index]->now());
    for (std::size_t k = 0; k < followers_.size(); ++k) {
        followers_[k]->tick();
        const int i = follower_index_[k];
        devices_.devices[i]->afterTick(clocks_[i]->now());
    }
    world_->step();
    clock_.advance(base::kTickPeriod);
    mocap_->tick();
    // The simulated operator (as LockstepSim's): arm, repeated every 0.5 s
    // until the leader reports armed, then take off.
    const Mode mode = leader_->status().mode;
    if (!takeoff_sent_) {
        if (mode == Mode::kArmed && auto_takeoff_) {
            ground_->command(link::Command::kTakeoff);
            takeoff_sent_ = true;
        } else if (mode == Mode::kDisarmed && ticks_ % 500 == 0 && ticks_ > 0) {
            ground_->command(link::Command::kArm);
        }
    }
    ground_->tick();
    ++ticks_;
}

bool UdpTeam::flyUntilSettled(double settle_s, double max_s) noexcept {
    double flying_since = -1.0;
    while (time() < max_s && !world_->crashed()) {
        step();
        if (leader_->status().mode != Mode::kFlying) {
            flying_since = -1.0;
        } else if (flying_since < 0) {
            flying_since = time();
        } else if (time() - flying_since >= settle_s) {
            return true;
        }
    }
    return false;
}

}  // namespace rigidlift::firmware::sil
