#include "firmware/runtime/board_devices.hpp"

#include <array>

#include "drivers/dronecan/messages.hpp"

namespace rigidlift::firmware::runtime {

std::unique_ptr<BoardDevices> BoardDevices::open(const BoardConfig& board, const hal::Clock& clock,
                                                 std::string& error) {
    std::unique_ptr<BoardDevices> d(new BoardDevices());
    const ImuDeviceConfig& imu = board.devices.imu;
    hal::linux_board::SpidevSettings spi;
    spi.speed_hz = static_cast<std::uint32_t>(imu.spi_speed);
    const int spi_fd = hal::linux_board::openSpidev(imu.device, spi, error);
    if (spi_fd < 0) return nullptr;
    d->spi_ = std::make_unique<hal::linux_board::SpidevDevice>(spi_fd, spi.speed_hz);
    d->imu_ = std::make_unique<drivers::Bmi160>(*d->spi_, clock, bmi160Config(imu));

    // The firmware reads only the ESCs' esc.Status; everything else on the bus
    // stays in the kernel.
    const std::array<hal::linux_board::SocketCanFilter, 1> filters{
        hal::linux_board::droneCanMessageFilter(drivers::dronecan::kEscStatusId)};
    const std::optional<int> can_fd =
        hal::linux_board::openSocketCan(board.devices.esc.interface, filters, error);
    if (!can_fd) return nullptr;
    d->can_ = std::make_unique<hal::linux_board::SocketCanBus>(*can_fd);
    d->escs_ = std::make_unique<drivers::DroneCanEscs>(*d->can_, clock,
                                                       droneCanEscConfig(board.devices.esc));
    return d;
}

hal::Nanoseconds BoardDevices::service(hal::Nanoseconds now) noexcept {
    imu_->service(now);
    return imu_->nextServiceTime();
}

}  // namespace rigidlift::firmware::runtime
