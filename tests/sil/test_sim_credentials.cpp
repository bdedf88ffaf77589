// The simulators' throw-away team keys (firmware/sil/sim_credentials.hpp):
// every role and the ground station share the run's key, each with its own
// non-zero session; the lockstep one is the seed's (a run is reproducible),
// another seed gives another key. The expected key for seed 1 is Python's
// hashlib.blake2b (RFC 7693), not this code's output:
//   hashlib.blake2b(b"rigidlift lockstep SIL team key" + (1).to_bytes(8, "little"),
//                   digest_size=32).hexdigest()[:16]
#include <set>
#include <string>

#include "firmware/sil/sim_credentials.hpp"

#include <CppUTest/TestHarness.h>

using namespace rigidlift;
using namespace rigidlift::firmware;

namespace {

std::string hexPrefix(const link::TeamKey& k, int bytes) {
    static constexpr char kDigits[] = "0123456789abcdef";
    std::string s;
    for (int i = 0; i < bytes; ++i) {
        s += kDigits[k[i] >> 4];
        s += kDigits[k[i] & 0x0F];
    }
    return s;
}

void checkSessions(const sil::SimCredentials& c) {
    std::set<std::uint64_t> all;
    for (int i = 0; i < control::kMaxVehicles; ++i) {
        CHECK(c.vehicle(i).session != 0);
        CHECK(c.vehicle(i).key == c.key);
        all.insert(c.vehicle(i).session);
    }
    CHECK(c.ground().session != 0);
    CHECK(c.ground().key == c.key);
    all.insert(c.ground().session);
    LONGS_EQUAL(control::kMaxVehicles + 1, all.size());
    CHECK(c.key != link::TeamKey{});
}

}  // namespace

TEST_GROUP(SimCredentials){};

TEST(SimCredentials, SeededAreTheSeedsAndDistinctPerRole) {
    const sil::SimCredentials a = sil::seededCredentials(1);
    STRCMP_EQUAL("475eb20ed5f278ae", hexPrefix(a.key, 8).c_str());
    checkSessions(a);
    const sil::SimCredentials again = sil::seededCredentials(1);
    CHECK(again.key == a.key);
    CHECK(again.ground_session == a.ground_session);
    CHECK(sil::seededCredentials(2).key != a.key);
}

TEST(SimCredentials, RandomDifferEachRun) {
    const sil::SimCredentials a = sil::randomCredentials();
    const sil::SimCredentials b = sil::randomCredentials();
    checkSessions(a);
    checkSessions(b);
    CHECK(a.key != b.key);  // 2^-256
}
