#include "hal/host/world_client.hpp"

namespace rigidlift::hal::host {

bool WorldClient::read(ImuSample& sample) noexcept {
    bool fresh = false;
    wire::ImuFrame frame;
    int reads = 0;
    for (; reads < kMaxDatagramsPerTick; ++reads) {
        const int n = link_.receive(buffer_);
        if (n == 0) break;
        if (n < 0 ||
            wire::decode(std::span<const std::uint8_t>(buffer_.data(), static_cast<std::size_t>(n)),
                         frame) != wire::Status::kOk ||
            frame.slot != slot_) {
            ++counters_.rejected;
            continue;
        }
        ++counters_.imu_frames;
        fresh = true;
        sample.time = clock_.now();
        for (int k = 0; k < 3; ++k) {
            sample.gyro(k) = frame.gyro[k];
            sample.accel(k) = frame.accel[k];
        }
    }
    if (reads == kMaxDatagramsPerTick) ++counters_.reads_at_bound;
    return fresh;
}

void WorldClient::write(const RotorCommands& commands, bool armed) noexcept {
    wire::MotorFrame frame;
    frame.slot = slot_;
    frame.armed = armed;
    for (int k = 0; k < kRotorsPerVehicle; ++k) {
        const double c = commands[k];
        frame.commands[k] = c < 0.0 ? 0.0 : (c > 1.0 ? 1.0 : c);
    }
    const std::size_t size = wire::encode(frame, buffer_);
    if (size == 0 || !link_.send(std::span<const std::uint8_t>(buffer_.data(), size)))
        ++counters_.send_failures;
}

}  // namespace rigidlift::hal::host
