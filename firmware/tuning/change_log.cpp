#include "firmware/tuning/change_log.hpp"

#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "firmware/tuning/param_store.hpp"

namespace rigidlift::firmware::tuning {

bool ParamChangeLog::open(const std::string& path, std::string& error) {
    close();
    file_ = std::fopen(path.c_str(), "w");
    if (file_ == nullptr) {
        error = path + ": cannot open for writing: " + std::strerror(errno);
        return false;
    }
    std::fputs("tick,t,revision,name,old,new\n", file_);
    return std::fflush(file_) == 0;
}

bool ParamChangeLog::write(std::uint64_t tick, std::uint32_t revision,
                           const ParamChangeSet& changes) {
    if (file_ == nullptr) return false;
    bool ok = true;
    for (int k = 0; k < changes.count; ++k) {
        const ParamChange& c = changes.changes[k];
        const std::uint64_t in_force = tickInForce(c, tick);
        ok = std::fprintf(file_, "%llu,%.3f,%u,%s,%s,%s\n",
                          static_cast<unsigned long long>(in_force),
                          static_cast<double>(in_force) / 1000.0, revision, c.name.data(),
                          formatValues(c.old_value.data(), c.width).c_str(),
                          formatValues(c.new_value.data(), c.width).c_str()) > 0 &&
             ok;
    }
    return std::fflush(file_) == 0 && ::fsync(::fileno(file_)) == 0 && ok;
}

bool ParamChangeLog::close() {
    if (file_ == nullptr) return true;
    const bool ok = std::fclose(file_) == 0;
    file_ = nullptr;
    return ok;
}

}  // namespace rigidlift::firmware::tuning
