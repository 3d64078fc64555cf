#pragma once
// Progress of a running table job, as `trajlut run` shows it: one self-overwriting line on a
// terminal, plain log lines (one per interval) when stdout/stderr is a file or a pipe.
#include <cstdint>
#include <cstdio>
#include <string>

namespace trajlut::cli {

struct ProgressSnapshot {
  std::uint64_t n_cells = 0;
  std::uint64_t done = 0;        // results stored (any solver status), resumed ones included
  std::uint64_t failed = 0;      // of done: solver failures + cells abandoned after worker losses
  std::uint64_t infeasible = 0;  // of done
  double elapsed_s = 0;          // since this process started the job
  std::string refinements;       // format_refinements of the job ("" for a single-pass table)
};

// Rate over this session only: cells already stored when the run resumed do not count, so
// a resumed run does not report an absurd rate.  The rate is 0 (ETA unknown, shown "--")
// until the first cell of this session lands.
struct ProgressRate {
  double cells_per_s = 0;
  double eta_s = -1;  // < 0: unknown
};
ProgressRate progress_rate(const ProgressSnapshot& now, std::uint64_t done_at_start);

// "1h02m", "3m05s", "42s", "--" for unknown.
std::string format_duration(double seconds);

// e.g. "  120/400 cells (30.0%)  failed 5  infeasible 2  3.41 cells/s  ETA 1m22s"
std::string format_progress(const ProgressSnapshot& now, std::uint64_t done_at_start);

class ProgressReporter {
 public:
  // tty: redraw one line with '\r' every call; otherwise print a full line at most every
  // log_interval_s seconds (plus the final one).
  ProgressReporter(std::FILE* out, bool tty, double log_interval_s, std::uint64_t done_at_start);
  void update(const ProgressSnapshot& now);
  void finish(const ProgressSnapshot& now);

 private:
  std::FILE* out_;
  bool tty_;
  double log_interval_s_;
  std::uint64_t done_at_start_;
  double last_log_s_ = -1e300;  // so the first update is logged
};

}  // namespace trajlut::cli
