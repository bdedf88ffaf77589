// A simulated run's team key: drawn at random for the run and forgotten with
// it (issue 15: "the lockstep and live SIL generate a throw-away key per
// run"), with a distinct random session nonce for every role it hands out.
// The MAC bytes never reach log.csv, so random keys keep runs reproducible.
#pragma once

#include "firmware/link_credentials.hpp"

namespace rigidlift::firmware {

class ThrowawayKeys {
  public:
    ThrowawayKeys();
    // The run's key with a new session nonce (never 0, never one handed out before).
    link::Credentials next();

  private:
    link::TeamKey key_{};
    std::uint64_t last_session_ = 0;
};

}  // namespace rigidlift::firmware
