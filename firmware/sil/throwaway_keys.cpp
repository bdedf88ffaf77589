#include "firmware/sil/throwaway_keys.hpp"

#include <sodium.h>

#include <stdexcept>

namespace rigidlift::firmware {

ThrowawayKeys::ThrowawayKeys() {
    if (sodium_init() < 0) throw std::runtime_error("libsodium: sodium_init failed");
    randombytes_buf(key_.data(), key_.size());
}

link::Credentials ThrowawayKeys::next() {
    link::Credentials c;
    c.key = key_;
    do {
        randombytes_buf(&c.session, sizeof c.session);
    } while (c.session == 0 || c.session == last_session_);
    last_session_ = c.session;
    return c;
}

}  // namespace rigidlift::firmware
