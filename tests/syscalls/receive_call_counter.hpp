// Counts the receive system calls this test process makes, by interposing
// libc's wrappers (receive_call_counter.cpp): the only way to observe from a
// test how many system calls a UdpLink spends on a burst of datagrams. A test
// double only in that it counts; every call goes on to the real function.
// Linked into syscall_tests alone, so no other binary's calls are touched.
#pragma once

namespace rigidlift::test {

struct ReceiveCalls {
    long recvmmsg = 0;
    long recvmsg = 0;
    long recvfrom = 0;  // recv() included: glibc's recv is recvfrom without an address
};

// Since the last reset.
ReceiveCalls receiveCalls() noexcept;
void resetReceiveCalls() noexcept;

}  // namespace rigidlift::test
