// rigidlift-rtbench [--mode leader|timer] [--seconds S] [--board FILE]
//                   [--priority P] [--cpu C]
//                   [--flood-rate R [--flood-kind stranger|spoofed]]
// The board's 1 kHz loop for S seconds on absolute CLOCK_MONOTONIC deadlines
// (SCHED_FIFO and locked memory when permitted); prints one JSON object with
// the wake-up lateness (exact quantiles of every wake-up and the timer's
// power-of-two histogram), deadline misses and the per-tick CPU time.
//   leader: the default. A team (FILE, default board/qdrone-pair-tuned.toml)
//           first flies in the host world as fast as it can until the leader
//           has been in flying mode for 2 s; then, every wake-up, the leader's
//           whole tick (LeaderCore::tick, real UDP over loopback to the
//           follower and the ground station) runs and its thread CPU time is
//           booked, followed on the same thread by the follower's tick, the
//           world's 1 ms step and the ground station (booked apart).
//   timer:  the wake-up alone (hal/linux only), as on a board with no work.
// --flood-rate R (leader mode): while the loop runs, a separate process floods
// the leader's ground-link port with R datagrams a second (sil/udp_flood.hpp:
// `stranger` from another address, `spoofed` from the ground station's own
// address with a wrong MAC; pinned to another CPU than --cpu). The JSON then
// reports what was sent and what the leader's ground link made of it, and how
// many genuine ground datagrams it still accepted.
// A benchmark, not a test: run it idle and under load.
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "base/time.hpp"
#include "firmware/config/board_config.hpp"
#include "firmware/config/config_error.hpp"
#include "firmware/sil/udp_flood.hpp"
#include "firmware/sil/udp_team.hpp"
#include "hal/linux/realtime.hpp"

namespace {

using rigidlift::hal::Nanoseconds;

Nanoseconds threadCpuNs() noexcept {
    timespec ts{};
    ::clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return static_cast<Nanoseconds>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

std::string loadAverage() {
    std::ifstream f("/proc/loadavg");
    std::string a, b, c;
    f >> a >> b >> c;
    return a + " " + b + " " + c;
}

// min, p50, p99, p99.9, max and mean of `v` (sorted in place), microseconds,
// as a JSON object. Quantile p: the smallest sample with at least p of all at
// or below it.
std::string summary(std::vector<Nanoseconds>& v) {
    if (v.empty()) return "null";
    std::sort(v.begin(), v.end());
    auto q = [&](double p) {
        const std::size_t k =
            static_cast<std::size_t>(std::ceil(p * static_cast<double>(v.size())));
        return 1e-3 * static_cast<double>(v[std::clamp<std::size_t>(k, 1, v.size()) - 1]);
    };
    double sum = 0;
    for (Nanoseconds x : v) sum += static_cast<double>(x);
    char out[256];
    std::snprintf(out, sizeof out,
                  "{\"min\": %.1f, \"p50\": %.1f, \"p99\": %.1f, \"p999\": %.1f, \"max\": %.1f, "
                  "\"mean\": %.2f}",
                  q(0.0), q(0.5), q(0.99), q(0.999), q(1.0),
                  1e-3 * sum / static_cast<double>(v.size()));
    return out;
}

}  // namespace

int main(int argc, char** argv) {
    using namespace rigidlift::firmware;
    using namespace rigidlift::hal::linux_board;
    CLI::App app{"1 kHz real-time loop benchmark: wake-up lateness and the leader's tick CPU"};
    std::string mode = "leader";
    std::string board_path = "board/qdrone-pair-tuned.toml";
    double seconds = 10.0;
    RealtimeSettings settings;
    double flood_rate = 0.0;
    std::string flood_kind = "spoofed";
    app.add_option("--mode", mode, "leader (the leader's tick in flight) or timer (wake-up only)")
        ->check(CLI::IsMember({"leader", "timer"}));
    app.add_option("--seconds", seconds, "how long the 1 kHz loop runs")
        ->check(CLI::Range(0.001, 24 * 3600.0));
    app.add_option("--board", board_path, "team file for --mode leader");
    app.add_option("--priority", settings.priority, "SCHED_FIFO priority")
        ->check(CLI::Range(1, 99));
    app.add_option("--cpu", settings.cpu, "CPU to pin the loop to, -1: any")
        ->check(CLI::Range(-1, 1023));
    app.add_option("--flood-rate", flood_rate,
                   "datagrams a second flooding the leader's ground port (0: none)")
        ->check(CLI::Range(0.0, 1'024'000.0));
    app.add_option("--flood-kind", flood_kind, "stranger or spoofed (the ground station's address)")
        ->check(CLI::IsMember({"stranger", "spoofed"}));
    try {
        app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        const int code = app.exit(e);
        return code == 0 ? 0 : kExitBadInput;
    }
    const bool leader_mode = mode == "leader";
    const long ticks = std::lround(seconds * 1000.0);
    const std::string load_before = loadAverage();

    // Boot (may allocate and throw): the board, the team, the flight up to hover.
    std::optional<BoardConfig> board;
    std::unique_ptr<sil::UdpTeam> team;
    try {
        if (leader_mode) {
            board.emplace(loadBoardConfig(board_path));
            std::vector<int> ids;
            for (int i = 0; i < board->vehicle_count; ++i) ids.push_back(board->vehicles[i].id);
            team = std::make_unique<sil::UdpTeam>(*board, sil::timingHoverScenario(ids), 1);
            if (!team->flyUntilSettled(2.0, 30.0)) {
                std::cerr << "rigidlift-rtbench: " << board_path
                          << ": the leader did not reach flying mode within 30 simulated s\n";
                return 1;
            }
        }
    } catch (const std::exception& e) {
        std::cerr << "rigidlift-rtbench: " << e.what() << "\n";
        return kExitBadInput;
    }
    // Every sample's slot exists (and is touched) before the loop: no heap in it.
    std::vector<Nanoseconds> lateness(static_cast<std::size_t>(ticks), 0);
    std::vector<Nanoseconds> tick_cpu(leader_mode ? lateness.size() : 0, 0);
    std::vector<Nanoseconds> others_cpu(tick_cpu.size(), 0);
    std::vector<Nanoseconds> clock_read(tick_cpu.size(), 0);

    // The flood's process, forked before this thread turns real-time (a child
    // would inherit SCHED_FIFO), on another CPU than the loop's.
    sil::UdpFlood flood;
    const bool flooding = leader_mode && flood_rate > 0.0;
    if (flooding) {
        sil::FloodTarget target;
        target.port = static_cast<std::uint16_t>(team->groundLink().localPort());
        target.peer_port = static_cast<std::uint16_t>(team->farLink(0).localPort());
        target.team_hash = link::teamFileHash(board->text);
        target.sender_id = link::kGroundStationId;
        const int cpus = static_cast<int>(::sysconf(_SC_NPROCESSORS_ONLN));
        const int flood_cpu = settings.cpu >= 0 && cpus > 1 ? (settings.cpu + 1) % cpus : -1;
        std::string error;
        if (!flood.start(
                flood_kind == "spoofed" ? sil::FloodKind::kSpoofed : sil::FloodKind::kStranger,
                target, flood_rate, flood_cpu, error)) {
            std::cerr << "rigidlift-rtbench: --flood-rate: " << error << "\n";
            return 1;
        }
    }
    const link::LinkCounters ground_before =
        leader_mode ? team->leader().groundReceiver().counters() : link::LinkCounters{};
    const UdpLink::Counters socket_before =
        leader_mode ? team->groundLink().counters() : UdpLink::Counters{};

#if defined(__SANITIZE_ADDRESS__)
    settings.lock_memory = false;  // ASan's shadow memory is terabytes of address space
#endif
    const std::string warnings = prepareRealtimeThread(settings);
    if (!warnings.empty()) std::cerr << "rigidlift-rtbench: warning: " << warnings << "\n";
    long not_flying = 0;
    const std::uint64_t commands_before =
        leader_mode ? team->follower(0).status().commands_received : 0;
    PeriodicTimer timer(1'000'000);
    timer.start();
    for (long k = 0; k < ticks; ++k) {
        lateness[static_cast<std::size_t>(k)] = std::max<Nanoseconds>(timer.wait(), 0);
        if (!leader_mode) continue;
        // The measurement's own cost right after the wake-up (one clock read
        // of it is inside each tick's figure), then the tick.
        const Nanoseconds r0 = threadCpuNs();
        const Nanoseconds t0 = threadCpuNs();
        team->tickLeader();
        const Nanoseconds t1 = threadCpuNs();
        team->stepOthers();
        const Nanoseconds t2 = threadCpuNs();
        tick_cpu[static_cast<std::size_t>(k)] = t1 - t0;
        others_cpu[static_cast<std::size_t>(k)] = t2 - t1;
        clock_read[static_cast<std::size_t>(k)] = t0 - r0;
        not_flying += team->leader().status().mode == Mode::kFlying ? 0 : 1;
    }

    const std::uint64_t flood_sent = flood.stop();
    const LatenessHistogram& h = timer.lateness();
    std::string buckets;
    for (int b = 0; b < LatenessHistogram::kBuckets; ++b)
        buckets += (b ? ", " : "") + std::to_string(h.buckets()[b]);
    long over_budget = 0;
    for (Nanoseconds c : tick_cpu) over_budget += c > 20'000 ? 1 : 0;
    std::cout << "{\"mode\": \"" << mode << "\", \"ticks\": " << h.count()
              << ", \"deadline_misses\": " << timer.deadlineMisses()
              << ", \"realtime\": " << (warnings.empty() ? "true" : "false")
              << ", \"loadavg_before\": \"" << load_before << "\", \"loadavg_after\": \""
              << loadAverage() << "\",\n \"lateness_us\": " << summary(lateness)
              << ",\n \"lateness_histogram_us_pow2\": [" << buckets << "]";
    if (leader_mode) {
        const std::uint64_t heard = team->follower(0).status().commands_received - commands_before;
        // The ground link's and every follower link's (refused or failed at flush).
        std::uint64_t send_failures = team->groundLink().counters().send_failures;
        if (const auto* socket = team->teamSocket()) {
            for (int k = 0; k < socket->peerCount(); ++k)
                send_failures +=
                    socket->peerCounters(k).send_refused + socket->peerCounters(k).flush_failures;
        }
        std::cout << ",\n \"leader_tick_cpu_us\": " << summary(tick_cpu)
                  << ",\n \"leader_ticks_over_20us\": " << over_budget
                  << ",\n \"cpu_clock_read_us\": " << summary(clock_read)
                  << ",\n \"follower_world_ground_cpu_us\": " << summary(others_cpu)
                  << ",\n \"ticks_not_flying\": " << not_flying
                  << ", \"follower_commands_received\": " << heard
                  << ", \"leader_send_failures\": " << send_failures;
        // The ground link over the loop: what reached the leader's socket and its receiver.
        const link::LinkCounters& g = team->leader().groundReceiver().counters();
        const UdpLink::Counters& sock = team->groundLink().counters();
        std::cout << ",\n \"ground_link\": {\"accepted\": " << g.accepted - ground_before.accepted
                  << ", \"bad_mac\": " << g.bad_mac - ground_before.bad_mac
                  << ", \"malformed\": " << g.malformed - ground_before.malformed
                  << ", \"strangers\": " << sock.foreign - socket_before.foreign
                  << ", \"kernel_drops\": " << sock.kernel_drops - socket_before.kernel_drops
                  << ", \"drains_at_bound\": " << g.drains_at_bound - ground_before.drains_at_bound
                  << "}";
        if (flooding) {
            std::cout << ",\n \"flood\": {\"kind\": \"" << flood_kind
                      << "\", \"rate_per_s\": " << flood_rate << ", \"sent\": " << flood_sent
                      << "}";
        }
    }
    std::cout << "}\n";
    return leader_mode && not_flying > 0 ? 1 : 0;
}
