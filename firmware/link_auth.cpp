#include "firmware/link_auth.hpp"

#include <sodium.h>

namespace rigidlift::firmware::link {

namespace {

// crypto_kdf's context: 8 bytes naming what the subkeys are for, so a key
// derived here is never the same as one derived for another purpose.
constexpr char kKdfContext[crypto_kdf_CONTEXTBYTES + 1] = "rlnk-mac";

static_assert(kTeamKeyBytes == crypto_kdf_KEYBYTES);
static_assert(kMacKeyBytes >= crypto_generichash_KEYBYTES_MIN &&
              kMacKeyBytes <= crypto_generichash_KEYBYTES_MAX);
static_assert(kMacBytes >= crypto_generichash_BYTES_MIN);

}  // namespace

MacKey deriveMacKey(const TeamKey& team_key, std::uint16_t sender,
                    std::uint16_t receiver) noexcept {
    // Idempotent and thread-safe; it picks the fastest BLAKE2b code for this
    // CPU. It fails only when the system offers no random source, which the
    // MAC itself does not use (the session nonces are drawn elsewhere).
    (void)sodium_init();
    MacKey k;
    const std::uint64_t subkey_id = (std::uint64_t{sender} << 16) | receiver;
    crypto_kdf_derive_from_key(k.bytes.data(), k.bytes.size(), subkey_id, kKdfContext,
                               team_key.data());
    return k;
}

MacTag computeMac(const MacKey& key, std::span<const std::uint8_t> covered) noexcept {
    MacTag tag{};
    crypto_generichash(tag.data(), tag.size(), covered.data(), covered.size(), key.bytes.data(),
                       key.bytes.size());
    return tag;
}

bool verifyMac(const MacKey& key, std::span<const std::uint8_t> covered,
               std::span<const std::uint8_t, kMacBytes> tag) noexcept {
    const MacTag expected = computeMac(key, covered);
    return crypto_verify_16(expected.data(), tag.data()) == 0;
}

}  // namespace rigidlift::firmware::link
