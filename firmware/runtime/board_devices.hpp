// The board's devices (`rigidlift-fw --hal linux`): the BMI160 over spidev
// and the DroneCAN ESCs over SocketCAN, as the team file's [imu] and [esc]
// name them. open() either returns them ready for the 1 kHz loop (the
// BMI160's start-up then runs on the runtime's device thread through
// service()) or says which device failed and why, naming its path.
#pragma once

#include <memory>
#include <optional>
#include <string>

#include "drivers/bmi160.hpp"
#include "drivers/dronecan_escs.hpp"
#include "firmware/config/board_config.hpp"
#include "firmware/device_tasks.hpp"
#include "hal/clock.hpp"
#include "hal/linux/socketcan.hpp"
#include "hal/linux/spidev.hpp"

namespace rigidlift::firmware::runtime {

class BoardDevices final : public DeviceTasks {
  public:
    // Nullptr and `error` like "/dev/spidev3.0: No such file or directory"
    // or "can0: Address family not supported by protocol".
    static std::unique_ptr<BoardDevices> open(const BoardConfig& board, const hal::Clock& clock,
                                              std::string& error);

    hal::Imu& imu() noexcept { return *imu_; }
    hal::Motors& motors() noexcept { return *escs_; }
    // The device thread: the BMI160's start-up steps and retries.
    hal::Nanoseconds service(hal::Nanoseconds now) noexcept override;
    void afterTick(hal::Nanoseconds) noexcept override {}

  private:
    BoardDevices() = default;
    std::unique_ptr<hal::linux_board::SpidevDevice> spi_;
    std::unique_ptr<drivers::Bmi160> imu_;
    std::unique_ptr<hal::linux_board::SocketCanBus> can_;
    std::unique_ptr<drivers::DroneCanEscs> escs_;
};

}  // namespace rigidlift::firmware::runtime
