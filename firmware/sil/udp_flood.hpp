// A datagram flood at one UDP port on loopback, from a separate process:
// what an attacker on the team's Wi-Fi can send without the team key
// (issue 15's flood measurement, rigidlift-rtbench --flood-rate).
//   stranger: plain UDP from an address that is not the link's peer. The
//             receiving UdpLink reads and drops each one as foreign.
//   spoofed:  raw IPv4 datagrams whose source is the link's peer (CAP_NET_RAW),
//             each a well-formed version-5 datagram of the team (header, team
//             hash, CRC all right) signed with a key that is not the team's:
//             the receiver pays the CRC and the MAC check before it drops it
//             as a bad MAC, the most a keyless sender can make it spend.
// The flood runs in a forked child, paced in batches of rate/1000 datagrams
// on absolute 1 ms deadlines (sendmmsg), until stop() kills it.
#pragma once

#include <netinet/in.h>
#include <sys/types.h>

#include <cstdint>
#include <string>

namespace rigidlift::firmware::sil {

enum class FloodKind : std::uint8_t { kStranger, kSpoofed };

struct FloodTarget {
    std::uint16_t port = 0;       // the receiving socket's port on 127.0.0.1
    std::uint16_t peer_port = 0;  // its peer's port: the spoofed source
    std::uint64_t team_hash = 0;  // of the team file (spoofed datagrams carry it)
    std::uint16_t sender_id = 0;  // the peer's vehicle id (0: the ground station)
};

class UdpFlood {
  public:
    // Forks the flooding child. False and `error` when a socket cannot be
    // opened (spoofed needs CAP_NET_RAW) or the fork fails.
    bool start(FloodKind kind, const FloodTarget& target, double rate_per_s, int cpu,
               std::string& error);
    // Kills and reaps the child; returns the datagrams it sent (again on a
    // second call).
    std::uint64_t stop() noexcept;
    ~UdpFlood() { stop(); }

  private:
    pid_t child_ = -1;
    std::uint64_t* sent_ = nullptr;  // shared with the child (MAP_SHARED)
    std::uint64_t last_sent_ = 0;
};

}  // namespace rigidlift::firmware::sil
