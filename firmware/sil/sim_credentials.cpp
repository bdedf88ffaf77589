#include "firmware/sil/sim_credentials.hpp"

#include <sodium.h>

#include <cstring>
#include <stdexcept>
#include <string_view>

#include "firmware/config/team_key.hpp"

namespace rigidlift::firmware::sil {
namespace {

void hash(std::string_view prefix, std::uint64_t seed, unsigned char* out, std::size_t size) {
    if (::sodium_init() < 0) throw std::runtime_error("libsodium: sodium_init failed");
    unsigned char le[8];
    for (int i = 0; i < 8; ++i) le[i] = static_cast<unsigned char>(seed >> (8 * i));
    crypto_generichash_state state;
    crypto_generichash_init(&state, nullptr, 0, size);
    crypto_generichash_update(&state, reinterpret_cast<const unsigned char*>(prefix.data()),
                              prefix.size());
    crypto_generichash_update(&state, le, sizeof le);
    crypto_generichash_final(&state, out, size);
}

}  // namespace

SimCredentials seededCredentials(std::uint64_t seed) {
    SimCredentials c;
    hash("rigidlift lockstep SIL team key", seed, c.key.data(), c.key.size());
    unsigned char h[16];
    hash("rigidlift lockstep SIL sessions", seed, h, sizeof h);
    std::uint64_t base = 0;
    for (int i = 0; i < 8; ++i) base |= static_cast<std::uint64_t>(h[i]) << (8 * i);
    base &= 0x7FFF'FFFF'FFFF'FFFFull;
    for (std::size_t i = 0; i < c.vehicle_session.size(); ++i) c.vehicle_session[i] = base + 1 + i;
    c.ground_session = base + 1 + c.vehicle_session.size();
    return c;
}

SimCredentials randomCredentials() {
    SimCredentials c;
    c.key = randomTeamKey();
    for (std::size_t i = 0; i < c.vehicle_session.size(); ++i) {
        bool repeated = true;
        while (repeated) {
            c.vehicle_session[i] = randomSessionNonce();
            repeated = false;
            for (std::size_t j = 0; j < i; ++j)
                repeated |= c.vehicle_session[j] == c.vehicle_session[i];
        }
    }
    bool repeated = true;
    while (repeated) {
        c.ground_session = randomSessionNonce();
        repeated = false;
        for (std::uint64_t s : c.vehicle_session) repeated |= s == c.ground_session;
    }
    return c;
}

}  // namespace rigidlift::firmware::sil
