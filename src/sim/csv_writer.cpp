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
  // The 64 KiB block above is the buffer: stdio's own would only copy it once more.
  std::setvbuf(file_, nullptr, _IONBF, 0);
}

CsvWriter::~CsvWriter() {
  if (file_ != nullptr) {
    if (used_ > 0 && !failed_) std::fwrite(buf_.get(), 1, used_, file_);
    std::fclose(file_);
  }
}

void CsvWriter::reserve(std::size_t n) {
  if (used_ + n > kBufSize) write_out();
}

void CsvWriter::write_out() {
  if (failed_) {  // reported once already; the rest of the output is lost
    used_ = 0;
    return;
  }
  const std::size_t n = used_;
  used_ = 0;
  if (std::fwrite(buf_.get(), 1, n, file_) != n || std::fflush(file_) != 0) {
    failed_ = true;
    throw std::runtime_error("write error on " + path_ + ": " + std::strerror(errno));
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
  char* p = buf_.get() + used_;
  char* const end = buf_.get() + kBufSize;
  const double a = std::fabs(v);
  if (v == 0.0) {
    *p++ = '0';
  } else if (a >= 1e-4 && a < 1e9) {
    // Fixed point with 9 decimals, trailing zeros dropped: integer arithmetic, about 4x faster
    // than to_chars(general). 1e-9 absolute resolution, at least 5 significant digits here.
    // a * 1e9 < 1e18 fits a long long; + 0.5 and truncation round half up (a > 0).
    const auto scaled = static_cast<long long>(a * 1e9 + 0.5);
    const long long ip = scaled / 1000000000LL, fp = scaled % 1000000000LL;
    if (v < 0) *p++ = '-';
    p = std::to_chars(p, end, ip).ptr;
    if (fp != 0) {
      *p++ = '.';
      long long f = fp;  // the nine decimals, written in place (reserve() left room)
      for (int i = 8; i >= 0; --i) {
        p[i] = static_cast<char>('0' + f % 10);
        f /= 10;
      }
      int n = 9;
      while (p[n - 1] == '0') --n;  // fp != 0: at least one digit stays
      p += n;
    }
  } else if (!std::isfinite(v)) {
    const char* s = std::isnan(v) ? "nan" : (v > 0 ? "inf" : "-inf");
    const std::size_t n = std::strlen(s);
    std::memcpy(p, s, n);
    p += n;
  } else {
    p = std::to_chars(p, end, v, std::chars_format::general, digits_).ptr;
  }
  used_ = static_cast<std::size_t>(p - buf_.get());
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

void CsvWriter::flush() { write_out(); }

}  // namespace smcmpc::sim
