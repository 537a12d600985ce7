#include "sim/csv_writer.hpp"

#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>

namespace smcmpc::sim {
namespace {
constexpr std::size_t kBufSize = 1 << 16;
}

CsvWriter::CsvWriter(const std::string& path, int significant_digits)
    : path_(path), buf_(new char[kBufSize]), digits_(significant_digits) {
  file_ = std::fopen(path.c_str(), "w");
  if (file_ == nullptr) {
    throw std::runtime_error("cannot write " + path + ": " + std::strerror(errno));
  }
}

CsvWriter::~CsvWriter() {
  if (file_ != nullptr) {
    if (used_ > 0) std::fwrite(buf_.get(), 1, used_, file_);
    std::fclose(file_);
  }
}

void CsvWriter::reserve(std::size_t n) {
  if (used_ + n > kBufSize) {
    if (std::fwrite(buf_.get(), 1, used_, file_) != used_) {
      throw std::runtime_error("write error on " + path_ + ": " + std::strerror(errno));
    }
    used_ = 0;
  }
}

void CsvWriter::sep() {
  if (!row_start_) buf_[used_++] = ',';
  row_start_ = false;
}

void CsvWriter::header(const std::vector<std::string>& columns) {
  for (const auto& c : columns) field(c.c_str());
  end_row();
  --rows_;  // the header is not a data row
}

void CsvWriter::field(double v) {
  reserve(40);
  sep();
  if (!std::isfinite(v)) {
    const char* s = std::isnan(v) ? "nan" : (v > 0 ? "inf" : "-inf");
    const std::size_t n = std::strlen(s);
    std::memcpy(buf_.get() + used_, s, n);
    used_ += n;
    return;
  }
  const auto r = std::to_chars(buf_.get() + used_, buf_.get() + kBufSize, v,
                               std::chars_format::general, digits_);
  used_ = static_cast<std::size_t>(r.ptr - buf_.get());
}

void CsvWriter::field(long v) {
  reserve(24);
  sep();
  const auto r = std::to_chars(buf_.get() + used_, buf_.get() + kBufSize, v);
  used_ = static_cast<std::size_t>(r.ptr - buf_.get());
}

void CsvWriter::field(const char* s) {
  const std::size_t n = std::strlen(s);
  reserve(n + 2);
  sep();
  std::memcpy(buf_.get() + used_, s, n);
  used_ += n;
}

void CsvWriter::end_row() {
  reserve(1);
  buf_[used_++] = '\n';
  row_start_ = true;
  ++rows_;
}

void CsvWriter::flush() {
  reserve(kBufSize);  // forces the buffer out
  if (std::fflush(file_) != 0) {
    throw std::runtime_error("write error on " + path_ + ": " + std::strerror(errno));
  }
}

}  // namespace smcmpc::sim
