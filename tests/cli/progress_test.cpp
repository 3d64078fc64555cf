// The progress arithmetic of `trajlut run`: rate over this session only, ETA, formatting,
// and no division by zero for empty grids or a rate not yet measured.
#include "progress.h"
#include "text_format.h"

#include <gtest/gtest.h>

namespace trajlut::cli {
namespace {

TEST(Progress, RateCountsOnlyThisSession) {
  ProgressSnapshot s;
  s.n_cells = 100;
  s.done = 40;  // 30 of them were stored before this run resumed
  s.elapsed_s = 5;
  const ProgressRate r = progress_rate(s, 30);
  EXPECT_DOUBLE_EQ(r.cells_per_s, 2.0);  // 10 new cells in 5 s
  EXPECT_DOUBLE_EQ(r.eta_s, 30.0);       // 60 left at 2 cells/s
}

TEST(Progress, UnknownRateBeforeTheFirstNewCell) {
  ProgressSnapshot s;
  s.n_cells = 10;
  s.done = 4;
  s.elapsed_s = 3;
  const ProgressRate r = progress_rate(s, 4);
  EXPECT_EQ(r.cells_per_s, 0.0);
  EXPECT_LT(r.eta_s, 0.0);
  s.done = 5;
  s.elapsed_s = 0;  // no time yet: still unknown, never inf
  EXPECT_LT(progress_rate(s, 4).eta_s, 0.0);
}

TEST(Progress, Formatting) {
  EXPECT_EQ(format_duration(-1), "--");
  EXPECT_EQ(format_duration(42.4), "42s");
  EXPECT_EQ(format_duration(185), "3m05s");
  EXPECT_EQ(format_duration(3720), "1h02m");
  ProgressSnapshot s;
  s.n_cells = 400;
  s.done = 120;
  s.failed = 5;
  s.infeasible = 2;
  s.elapsed_s = 40;
  EXPECT_EQ(format_progress(s, 0),
            "120/400 cells (30.0%)  failed 5  infeasible 2  3.00 cells/s  ETA 1m33s");
  ProgressSnapshot empty;  // an empty grid is complete, not 0/0
  EXPECT_EQ(format_progress(empty, 0),
            "0/0 cells (100.0%)  failed 0  infeasible 0  0.00 cells/s  ETA --");
}

// Job names reach the terminal in status and run lines: control characters are escaped.
TEST(TextFormat, ControlCharactersInNamesAreEscaped) {
  EXPECT_EQ(printable("catch"), "catch");
  EXPECT_EQ(printable("a\x1b[2Jb\r\n\x7f"), "a\\x1b[2Jb\\x0d\\x0a\\x7f");
  EXPECT_EQ(printable("caf\xc3\xa9"), "caf\xc3\xa9");  // UTF-8 passes
}

}  // namespace
}  // namespace trajlut::cli
