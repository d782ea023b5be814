// How both backends fill Backend::op_times(): a TimedOp lives for one public op call and adds its host wall
// time, and its time on the backend's op clock, to an OpRecorder. Two clock reads per call and no waits.
#pragma once
#include <chrono>
#include <functional>
#include <string>
#include <utility>

#include "../backend.hpp"

namespace pe {

class OpRecorder {
public:
    // `op_clock`: cumulative seconds of the backend's own clock (Vulkan: device time so far); empty: the host
    // timer, so an op's seconds are its host seconds.
    OpRecorder(std::string clock, std::function<double()> op_clock) : op_clock_(std::move(op_clock)) {
        times_.clock = std::move(clock);
    }
    const OpTimes& times() const { return times_; }

private:
    friend class TimedOp;
    OpTimes times_;
    std::function<double()> op_clock_;
    int depth_ = 0;   // ops running now: an op a backend calls inside another counts as the outer one
};

class TimedOp {
public:
    // A continuation adds its time to the op's without counting another call: the wait of an op that was
    // submitted in one call and finished in another (Backend::start_breed, finish_breed).
    enum class Count { call, continuation };
    TimedOp(OpRecorder& recorder, Op op, Count count = Count::call)
        : recorder_(recorder), op_(op), outer_(recorder.depth_++ == 0), count_(count) {
        if (!outer_) return;
        host_start_ = std::chrono::steady_clock::now();
        if (recorder_.op_clock_) clock_start_ = recorder_.op_clock_();
    }
    // A call that throws counts too: its time was spent.
    ~TimedOp() {
        --recorder_.depth_;
        if (!outer_) return;
        const double host = std::chrono::duration<double>(std::chrono::steady_clock::now() - host_start_).count();
        OpTime& time = recorder_.times_[op_];
        if (count_ == Count::call) ++time.calls;
        time.host_seconds += host;
        time.seconds += recorder_.op_clock_ ? recorder_.op_clock_() - clock_start_ : host;
    }
    TimedOp(const TimedOp&) = delete;
    TimedOp& operator=(const TimedOp&) = delete;

private:
    OpRecorder& recorder_;
    Op op_;
    bool outer_;
    Count count_;
    std::chrono::steady_clock::time_point host_start_{};
    double clock_start_ = 0;
};

}  // namespace pe
