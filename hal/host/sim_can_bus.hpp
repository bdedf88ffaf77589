// A simulated CAN bus for one vehicle: the driver's endpoint is a hal::CanBus,
// device models (hal/host/esc_model) attach as nodes. Deterministic and
// allocation-free after construction: fixed-capacity queues, time from the
// same hal::Clock as the firmware.
//
// Timing: a frame the driver sends in tick t goes into the transmit queue;
// step() (the simulator calls it once per tick, after the firmware's tick)
// delivers it to every node, then lets each node run (poll), and what the
// nodes transmit lands in the driver's receive queue, read in tick t + 1.
// Nodes do not hear each other (the ESC models only listen to the driver).
// An optional observer sees every frame as it goes on the bus (the SIL's
// candump log).
#pragma once

#include <array>
#include <cstdint>

#include "hal/can_bus.hpp"
#include "hal/clock.hpp"

namespace rigidlift::hal::host {

class CanNode {
  public:
    virtual ~CanNode() = default;
    // A frame from the driver, at bus time `now`.
    virtual void onFrame(const CanFrame& frame, Nanoseconds now) noexcept = 0;
    // Runs once per step() after the frames were delivered.
    virtual void poll(Nanoseconds now) noexcept = 0;
};

class CanFrameObserver {
  public:
    virtual ~CanFrameObserver() = default;
    // from_driver: sent by the driver's endpoint, else by a node.
    virtual void onBusFrame(Nanoseconds now, const CanFrame& frame, bool from_driver) noexcept = 0;
};

class SimCanBus {
  public:
    static constexpr int kMaxNodes = 8;
    static constexpr int kQueueCapacity = 128;  // frames, each direction

    explicit SimCanBus(const Clock& clock) : clock_(clock), endpoint_(*this) {}
    SimCanBus(const SimCanBus&) = delete;
    SimCanBus& operator=(const SimCanBus&) = delete;

    // The driver's side of the bus.
    CanBus& driverEndpoint() noexcept { return endpoint_; }
    // False when kMaxNodes are attached already.
    bool attach(CanNode& node) noexcept;
    void setObserver(CanFrameObserver* observer) noexcept { observer_ = observer; }

    // A node transmits (towards the driver); false when the queue is full or
    // the bus is off.
    bool transmit(const CanFrame& frame) noexcept;
    // Delivers the driver's frames to the nodes, then polls the nodes.
    void step() noexcept;

    // Fault injection: the driver's controller goes bus-off (sends fail,
    // nothing is received) and, on false, restarts. Error frames count up.
    void setBusOff(bool off) noexcept;
    void injectErrorFrames(std::uint64_t count) noexcept { status_.error_frames += count; }

    std::uint64_t framesFromDriver() const noexcept { return from_driver_; }
    std::uint64_t framesFromNodes() const noexcept { return from_nodes_; }
    std::uint64_t nodeDrops() const noexcept { return node_drops_; }

  private:
    struct Queue {
        std::array<CanFrame, kQueueCapacity> frames{};
        int head = 0;
        int size = 0;
        bool push(const CanFrame& f) noexcept;
        bool pop(CanFrame& f) noexcept;
    };
    class Endpoint final : public CanBus {
      public:
        explicit Endpoint(SimCanBus& bus) : bus_(bus) {}
        bool send(const CanFrame& frame) noexcept override;
        bool receive(CanFrame& frame) noexcept override;
        CanBusStatus status() const noexcept override { return bus_.status_; }

      private:
        SimCanBus& bus_;
    };

    const Clock& clock_;
    Endpoint endpoint_;
    std::array<CanNode*, kMaxNodes> nodes_{};
    int node_count_ = 0;
    CanFrameObserver* observer_ = nullptr;
    Queue to_nodes_;
    Queue to_driver_;
    CanBusStatus status_{};
    std::uint64_t from_driver_ = 0;
    std::uint64_t from_nodes_ = 0;
    std::uint64_t node_drops_ = 0;
};

}  // namespace rigidlift::hal::host
