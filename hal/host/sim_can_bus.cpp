#include "hal/host/sim_can_bus.hpp"

namespace rigidlift::hal::host {

bool SimCanBus::Queue::push(const CanFrame& f) noexcept {
    if (size == kQueueCapacity) return false;
    frames[(head + size) % kQueueCapacity] = f;
    ++size;
    return true;
}

bool SimCanBus::Queue::pop(CanFrame& f) noexcept {
    if (size == 0) return false;
    f = frames[head];
    head = (head + 1) % kQueueCapacity;
    --size;
    return true;
}

bool SimCanBus::attach(CanNode& node) noexcept {
    if (node_count_ == kMaxNodes) return false;
    nodes_[node_count_++] = &node;
    return true;
}

bool SimCanBus::transmit(const CanFrame& frame) noexcept {
    if (status_.bus_off || !to_driver_.push(frame)) {
        ++node_drops_;
        if (!status_.bus_off) ++status_.rx_overflows;  // the driver's receive queue is full
        return false;
    }
    ++from_nodes_;
    if (observer_ != nullptr) observer_->onBusFrame(clock_.now(), frame, false);
    return true;
}

void SimCanBus::step() noexcept {
    const Nanoseconds now = clock_.now();
    CanFrame frame;
    while (to_nodes_.pop(frame))
        for (int k = 0; k < node_count_; ++k) nodes_[k]->onFrame(frame, now);
    for (int k = 0; k < node_count_; ++k) nodes_[k]->poll(now);
}

void SimCanBus::setBusOff(bool off) noexcept {
    if (off && !status_.bus_off) {
        ++status_.bus_off_count;
        to_nodes_ = Queue{};
        to_driver_ = Queue{};
    }
    if (!off && status_.bus_off) ++status_.restarts;
    status_.bus_off = off;
}

bool SimCanBus::Endpoint::send(const CanFrame& frame) noexcept {
    if (bus_.status_.bus_off || frame.size > 8 || frame.id > kCanExtendedIdMask ||
        !bus_.to_nodes_.push(frame)) {
        ++bus_.status_.send_failures;
        return false;
    }
    ++bus_.from_driver_;
    if (bus_.observer_ != nullptr) bus_.observer_->onBusFrame(bus_.clock_.now(), frame, true);
    return true;
}

bool SimCanBus::Endpoint::receive(CanFrame& frame) noexcept {
    if (bus_.status_.bus_off) return false;
    return bus_.to_driver_.pop(frame);
}

}  // namespace rigidlift::hal::host
