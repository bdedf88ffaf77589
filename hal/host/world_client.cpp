#include "hal/host/world_client.hpp"

namespace rigidlift::hal::host {

bool WorldClient::poll() noexcept {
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
        frame_ = frame;
        for (int k = 0; k < 3; ++k) {
            truth_.gyro(k) = frame.gyro[k];
            truth_.accel(k) = frame.accel[k];
        }
    }
    if (reads == kMaxDatagramsPerTick) ++counters_.reads_at_bound;
    return fresh;
}

void WorldClient::setRotor(int rotor, double command, bool running) noexcept {
    if (rotor < 0 || rotor >= kRotorsPerVehicle) return;
    const double c = command < 0.0 ? 0.0 : (command > 1.0 ? 1.0 : command);
    rotors_[rotor] = running ? c : 0.0;
}

void WorldClient::flush() noexcept {
    wire::MotorFrame frame;
    frame.slot = slot_;
    // A stopped rotor is commanded 0: the world's thrust model gives 0 there
    // and spins it down through the motor lag, as an ESC that stops.
    frame.armed = true;
    for (int k = 0; k < kRotorsPerVehicle; ++k) frame.commands[k] = rotors_[k];
    const std::size_t size = wire::encode(frame, buffer_);
    if (size == 0 || !link_.send(std::span<const std::uint8_t>(buffer_.data(), size)))
        ++counters_.send_failures;
}

}  // namespace rigidlift::hal::host
