// Sample statistics for the device models' noise tests.
#pragma once

#include <cmath>

namespace rigidlift::test {

// Mean and standard deviation accumulated in one pass (Welford).
struct Moments {
    long n = 0;
    double mean = 0.0, m2 = 0.0;
    void add(double x) {
        ++n;
        const double d = x - mean;
        mean += d / static_cast<double>(n);
        m2 += d * (x - mean);
    }
    double sigma() const { return std::sqrt(m2 / static_cast<double>(n - 1)); }
};

}  // namespace rigidlift::test
