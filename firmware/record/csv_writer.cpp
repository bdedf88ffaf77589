#include "firmware/record/csv_writer.hpp"

#include <unistd.h>

#include <charconv>
#include <cmath>
#include <cstring>

namespace rigidlift::firmware {

CsvWriter::CsvWriter(const std::string& path) {
    file_ = std::fopen(path.c_str(), "w");
    if (file_ != nullptr) std::setvbuf(file_, buffer_.data(), _IOFBF, buffer_.size());
}

CsvWriter::~CsvWriter() {
    close();
}

void CsvWriter::put(const char* s, std::size_t n) noexcept {
    if (file_ != nullptr && std::fwrite(s, 1, n, file_) != n) error_ = true;
}

void CsvWriter::separator() noexcept {
    if (row_started_) put(",", 1);
    row_started_ = true;
}

void CsvWriter::text(const char* s) noexcept {
    separator();
    put(s, std::strlen(s));
}

void CsvWriter::number(double v) noexcept {
    separator();
    if (std::isnan(v)) {
        put("nan", 3);
        return;
    }
    char tmp[32];
    // 7 significant digits: 0.1 um at 1 m, far below every noise in the world.
    const auto r = std::to_chars(tmp, tmp + sizeof tmp, v, std::chars_format::general, 7);
    put(tmp, static_cast<std::size_t>(r.ptr - tmp));
}

void CsvWriter::integer(long long v) noexcept {
    separator();
    char tmp[24];
    const auto r = std::to_chars(tmp, tmp + sizeof tmp, v);
    put(tmp, static_cast<std::size_t>(r.ptr - tmp));
}

void CsvWriter::endRow() noexcept {
    put("\n", 1);
    row_started_ = false;
}

bool CsvWriter::flush() noexcept {
    if (file_ == nullptr) return !error_;
    if (std::fflush(file_) != 0) error_ = true;
    if (::fdatasync(::fileno(file_)) != 0) error_ = true;
    return !error_;
}

bool CsvWriter::close() noexcept {
    if (file_ == nullptr) return !error_;
    if (std::fflush(file_) != 0) error_ = true;
    if (::fsync(::fileno(file_)) != 0) error_ = true;
    if (std::fclose(file_) != 0) error_ = true;
    file_ = nullptr;
    return !error_;
}

}  // namespace rigidlift::firmware
