#include "progress.h"

#include <cmath>
#include <cstdio>

namespace trajlut::cli {

ProgressRate progress_rate(const ProgressSnapshot& now, std::uint64_t done_at_start) {
  ProgressRate rate;
  const std::uint64_t new_cells = now.done > done_at_start ? now.done - done_at_start : 0;
  // Guard the division: no time elapsed or nothing new yet means "unknown", never inf/NaN.
  if (new_cells == 0 || !(now.elapsed_s > 0)) return rate;
  rate.cells_per_s = static_cast<double>(new_cells) / now.elapsed_s;
  const std::uint64_t remaining = now.n_cells > now.done ? now.n_cells - now.done : 0;
  rate.eta_s = static_cast<double>(remaining) / rate.cells_per_s;
  return rate;
}

std::string format_duration(double seconds) {
  if (!(seconds >= 0) || !std::isfinite(seconds)) return "--";
  const long total = std::lround(seconds);
  const long h = total / 3600;
  const long m = (total % 3600) / 60;
  const long s = total % 60;
  char buf[32];
  if (h > 0) {
    std::snprintf(buf, sizeof buf, "%ldh%02ldm", h, m);
  } else if (m > 0) {
    std::snprintf(buf, sizeof buf, "%ldm%02lds", m, s);
  } else {
    std::snprintf(buf, sizeof buf, "%lds", s);
  }
  return buf;
}

std::string format_progress(const ProgressSnapshot& now, std::uint64_t done_at_start) {
  const ProgressRate rate = progress_rate(now, done_at_start);
  // An empty grid is 100% done (nothing to do), not a division by zero.
  const double percent =
      now.n_cells == 0 ? 100.0 : 100.0 * static_cast<double>(now.done) / now.n_cells;
  char buf[256];
  std::snprintf(buf, sizeof buf,
                "%llu/%llu cells (%.1f%%)  failed %llu  infeasible %llu  %.2f cells/s  ETA %s",
                static_cast<unsigned long long>(now.done),
                static_cast<unsigned long long>(now.n_cells), percent,
                static_cast<unsigned long long>(now.failed),
                static_cast<unsigned long long>(now.infeasible), rate.cells_per_s,
                format_duration(rate.eta_s).c_str());
  return now.refinements.empty() ? std::string(buf) : std::string(buf) + "  " + now.refinements;
}

ProgressReporter::ProgressReporter(std::FILE* out, bool tty, double log_interval_s,
                                   std::uint64_t done_at_start)
    : out_(out), tty_(tty), log_interval_s_(log_interval_s), done_at_start_(done_at_start) {}

void ProgressReporter::update(const ProgressSnapshot& now) {
  if (tty_) {
    // \r and clear-to-end-of-line: redraw in place, never leave stale characters.
    std::fprintf(out_, "\r\033[K%s", format_progress(now, done_at_start_).c_str());
    std::fflush(out_);
    return;
  }
  if (now.elapsed_s - last_log_s_ < log_interval_s_) return;
  last_log_s_ = now.elapsed_s;
  std::fprintf(out_, "progress: %s\n", format_progress(now, done_at_start_).c_str());
  std::fflush(out_);
}

void ProgressReporter::finish(const ProgressSnapshot& now) {
  if (tty_) {
    std::fprintf(out_, "\r\033[K%s\n", format_progress(now, done_at_start_).c_str());
  } else {
    std::fprintf(out_, "progress: %s\n", format_progress(now, done_at_start_).c_str());
  }
  std::fflush(out_);
}

}  // namespace trajlut::cli
