// End-to-end farm tests: real trajlut-coordinator and trajlut-worker processes
// on tcp://127.0.0.1, a real SQLite file, the real planner on a 2x2x2 grid of
// examples/catch.yaml (8 cells).  Timing: farm_harness.h (heartbeat 250 ms x liveness 4).
#include <gtest/gtest.h>
#include <signal.h>
#include <sqlite3.h>
#include <sys/wait.h>

#include <cmath>
#include <fstream>
#include <set>
#include <thread>
#include <zmq.hpp>
#include <zmq_addon.hpp>

#include "farm_harness.h"
#include "trajlut/test_support/schema_v1.h"
#include "trajlut/common/scenario.h"
#include "trajlut/coordinator/job_grid.h"
#include "trajlut/planner/cell_solver.h"
#include "trajlut/proto/convert.h"
#include "trajlut/proto/curve_keys.h"
#include "trajlut/proto/wire.h"
#include "trajlut/store/schema.h"
#include "trajlut/store/store.h"

namespace trajlut::farm_test {
namespace {

using namespace std::chrono_literals;

// Generous bound for a small job: 8 cells on 1-2 single-thread CPU workers on
// a loaded 2-core machine.
constexpr auto kJobTimeout = 120s;
// A dead worker's cells must be re-issued within liveness x interval (1 s)
// after its last message; the slack covers one poll wake-up (<= one interval),
// the 20 ms polling of this test and process-scheduling delays on a loaded
// 2-core CI machine.
constexpr auto kReissueBound = std::chrono::milliseconds(kHeartbeatMs * kLiveness) + 1500ms;

const proto::JobStatus& job_of(const proto::StatusReply& s, std::uint64_t id) {
  for (const auto& j : s.jobs()) {
    if (j.job_id() == id) return j;
  }
  throw std::runtime_error("job not in status");
}

bool job_finished(const Farm& farm, std::uint64_t id) {
  try {
    return job_of(farm.status(id), id).state() == "done";
  } catch (const coordinator::ClientError&) {
    return false;  // coordinator restarting
  }
}

// Every cell of the job has exactly one row, in a final state.
void expect_complete_table(const std::string& db_path, std::uint64_t job, std::int64_t n_cells) {
  const Db db(db_path);
  const std::string j = std::to_string(job);
  EXPECT_EQ(db.scalar("SELECT count(*) FROM cells WHERE job_id=" + j), n_cells);
  EXPECT_EQ(db.scalar("SELECT count(DISTINCT cell_id) FROM cells WHERE job_id=" + j), n_cells);
  EXPECT_EQ(db.scalar("SELECT count(*) FROM cells WHERE job_id=" + j +
                      " AND state IN ('done','failed') AND status IS NOT NULL"),
            n_cells);
  EXPECT_EQ(db.text("PRAGMA integrity_check"), "ok");
}

// What the worker would be doing: the in-flight cells of the worker with `pid`.
std::vector<proto::CellRef> in_flight_of(const proto::StatusReply& s, pid_t pid) {
  for (const auto& w : s.workers()) {
    if (w.pid() == pid) return {w.in_flight().begin(), w.in_flight().end()};
  }
  return {};
}

// Freezes a worker in the middle of a cell: waits until it has held the same
// lease for 40 ms (an idle worker reads a CELL within milliseconds, so by
// then it is solving it rather than having it unread in a socket buffer; and
// catch.yaml cells take only ~0.1-0.3 s on an idle machine, so a longer wait
// could outlast every cell of the job and never fire),
// SIGSTOPs it, and confirms in the status that it still holds that cell (a
// stopped worker cannot report it done any more).  Retries when the cell
// finished just before the stop.
std::vector<proto::CellRef> freeze_holding_worker(Farm& farm, Process& worker) {
  constexpr auto kLeaseAge = 40ms;
  std::string seen;  // "job/cell/attempt" of the lease being timed
  auto seen_since = std::chrono::steady_clock::now();
  const auto key = [](const std::vector<proto::CellRef>& cells) {
    return cells.empty() ? std::string()
                         : std::to_string(cells[0].job_id()) + "/" +
                               std::to_string(cells[0].cell_id()) + "/" +
                               std::to_string(cells[0].attempt());
  };
  const auto deadline = std::chrono::steady_clock::now() + kJobTimeout;
  while (std::chrono::steady_clock::now() < deadline) {
    const std::string now_key = key(in_flight_of(farm.status(), worker.pid()));
    if (now_key != seen) {
      seen = now_key;
      seen_since = std::chrono::steady_clock::now();
    } else if (!seen.empty() && std::chrono::steady_clock::now() - seen_since >= kLeaseAge) {
      worker.signal(SIGSTOP);
      // Let anything it sent before the stop reach the coordinator.
      std::this_thread::sleep_for(50ms);
      const auto cells = in_flight_of(farm.status(), worker.pid());
      if (key(cells) == seen) return cells;
      worker.signal(SIGCONT);
      seen.clear();
    }
    std::this_thread::sleep_for(20ms);
  }
  return {};
}

TEST(FarmEndToEnd, SmallJobCompletesWithTwoWorkersOneRowPerCell) {
  TempDir dir;
  Farm farm(dir);
  farm.start_coordinator();
  farm.start_worker("w1");
  farm.start_worker("w2");
  const proto::JobSpec spec = small_catch_job();
  const proto::SubmitReply sub = farm.client().submit(spec);
  ASSERT_EQ(sub.n_cells(), 8u);
  ASSERT_TRUE(wait_until([&] { return job_finished(farm, sub.job_id()); }, kJobTimeout))
      << farm.coordinator->log();
  const proto::StatusReply st = farm.status(sub.job_id());
  const proto::JobStatus& js = job_of(st, sub.job_id());
  EXPECT_EQ(js.done(), 8u);
  EXPECT_EQ(js.failed(), 0u);
  EXPECT_EQ(js.converged() + js.infeasible() + js.solver_failed(), 8u);
  EXPECT_EQ(st.counters().results_stored(), 8u);
  EXPECT_EQ(st.counters().late_results_discarded() + st.counters().duplicate_results_discarded(),
            0u);
  // Cells take longer than the 1 s liveness window here, so this also shows
  // that heartbeats keep flowing while every solver thread is busy.
  EXPECT_EQ(st.counters().worker_losses(), 0u);
  expect_complete_table(farm.db, sub.job_id(), 8);

  const Db db(farm.db);
  // Both workers took part (each offers one credit, so the first two cells go one to each).
  EXPECT_EQ(db.scalar("SELECT count(DISTINCT worker) FROM cells WHERE job_id=1"), 2);
  // Sizes of the stored arrays agree with their counts (the JSON round trip).
  for (const auto& row : db.rows("SELECT n_joints, n_ctrl, json_array_length(coefficients), "
                                 "n_via, json_array_length(t_via), json_array_length(q_via) "
                                 "FROM cells WHERE job_id=1")) {
    EXPECT_GT(std::stoi(row[0]), 0);
    EXPECT_EQ(std::stoi(row[0]) * std::stoi(row[1]), std::stoi(row[2]));
    EXPECT_EQ(std::stoi(row[3]), std::stoi(row[4]));
    EXPECT_EQ(std::stoi(row[3]) * std::stoi(row[0]), std::stoi(row[5]));
  }
  // Seeds come only from converged axis neighbours, at most --max-seeds (4).
  // On the 2x2x2 grid the neighbours of cell c are c xor 1, 2 and 4 (SQLite
  // has no xor: a ^ b = (a | b) - (a & b)).
  const auto seeds = db.rows(
      "SELECT c.cell_id, c.n_seeds, (SELECT count(*) FROM cells n WHERE n.job_id=1 AND "
      "n.status='converged' AND n.cell_id IN ((c.cell_id|1)-(c.cell_id&1), "
      "(c.cell_id|2)-(c.cell_id&2), (c.cell_id|4)-(c.cell_id&4))) FROM cells c WHERE c.job_id=1");
  for (const auto& row : seeds) {
    EXPECT_LE(std::stoi(row[1]), std::stoi(row[2])) << "cell " << row[0];
  }
  RecordProperty("converged", static_cast<int>(js.converged()));
  RecordProperty("infeasible", static_cast<int>(js.infeasible()));
  // Submitting the same spec again with resume_existing returns the same job
  // (how `trajlut run` resumes) and writes nothing.
  proto::JobSpec again = spec;
  again.set_resume_existing(true);
  const proto::SubmitReply resumed = farm.client().submit(again);
  EXPECT_TRUE(resumed.resumed());
  EXPECT_EQ(resumed.job_id(), sub.job_id());
  EXPECT_EQ(db.scalar("SELECT count(*) FROM jobs"), 1);
  EXPECT_EQ(db.scalar("SELECT count(*) FROM cells"), 8);
  // SIGTERM stops the coordinator cleanly.
  farm.coordinator->signal(SIGTERM);
  const int exit_status = farm.coordinator->wait_for(5s);
  EXPECT_TRUE(exit_status != -1 && WIFEXITED(exit_status) && WEXITSTATUS(exit_status) == 0)
      << farm.coordinator->log();

  // The sqlite3 command-line tool reads the same table.
  const std::string cmd = "sqlite3 -readonly '" + farm.db + "' 'SELECT count(*) FROM cells'";
  if (FILE* p = popen(cmd.c_str(), "r")) {
    char buf[64] = {};
    const bool got = std::fgets(buf, sizeof buf, p) != nullptr;
    const int rc = pclose(p);
    if (WIFEXITED(rc) && WEXITSTATUS(rc) == 0) {
      ASSERT_TRUE(got);
      EXPECT_EQ(std::string(buf), "8\n");
    } else {
      GTEST_LOG_(WARNING) << "sqlite3 CLI not available; checked through the SQLite API only";
    }
  }

  // The farm transports the planner's result faithfully: cell 0 is the first
  // one issued (rank 0, so no solved neighbours, no seeds); solving it here with
  // the same planner on the CPU must give the same numbers.  Tolerance: the
  // result went through protobuf doubles and JSON with 17 significant digits,
  // both exact, and the solver is deterministic on one machine -> 1e-12 relative.
  ASSERT_EQ(db.scalar("SELECT n_seeds FROM cells WHERE job_id=1 AND cell_id=0"), 0);
  const auto stored = db.rows("SELECT params, cost, T, status, iterations FROM cells "
                              "WHERE job_id=1 AND cell_id=0")[0];
  auto scenario = std::make_shared<const Scenario>(
      parse_scenario(proto::from_proto(spec.scenario())));
  planner::CellSolver solver(scenario, planner::SolverConfig{});
  const CellResult local = solver.solve(scenario->cell_params(0), {});
  EXPECT_NEAR(std::stod(stored[1]), local.cost, 1e-12 * std::max(1.0, std::abs(local.cost)));
  EXPECT_NEAR(std::stod(stored[2]), local.T, 1e-12 * std::max(1.0, local.T));
  EXPECT_EQ(stored[3], proto::status_name(static_cast<proto::CellStatus>(local.status)));
  EXPECT_EQ(std::stoi(stored[4]), local.iterations);
}

TEST(FarmReliability, Kill9WorkerMidCellIsReissuedWithinLiveness) {
  TempDir dir;
  Farm farm(dir);
  farm.start_coordinator();
  Process& victim = farm.start_worker("victim");
  farm.start_worker("survivor");
  const proto::SubmitReply sub = farm.client().submit(small_catch_job());
  const std::vector<proto::CellRef> held = freeze_holding_worker(farm, victim);
  ASSERT_FALSE(held.empty()) << "the victim never held a cell";
  victim.signal(SIGKILL);
  const auto killed_at = std::chrono::steady_clock::now();
  // Re-issued: the cell is leased to the survivor (or already solved by it).
  const auto reissued = [&] {
    const proto::StatusReply s = farm.status();
    for (const auto& w : s.workers()) {
      if (w.pid() == victim.pid()) return false;
    }
    return s.counters().worker_losses() >= 1 && s.counters().cells_reissued() >= held.size();
  };
  ASSERT_TRUE(wait_until(reissued, 10s));
  EXPECT_LT(std::chrono::steady_clock::now() - killed_at, kReissueBound);
  ASSERT_TRUE(wait_until([&] { return job_finished(farm, sub.job_id()); }, kJobTimeout));
  expect_complete_table(farm.db, sub.job_id(), 8);
  const Db db(farm.db);
  EXPECT_EQ(db.scalar("SELECT count(*) FROM cells WHERE state='done'"), 8);
  EXPECT_EQ(db.scalar("SELECT count(*) FROM cells WHERE worker='victim'") +
                db.scalar("SELECT count(*) FROM cells WHERE worker='survivor'"),
            8);
  for (const auto& c : held) {
    // The killed attempt's cell was solved by another attempt, with one loss recorded.
    const std::string where = " FROM cells WHERE cell_id=" + std::to_string(c.cell_id());
    EXPECT_EQ(db.text("SELECT worker" + where), "survivor");
    EXPECT_GT(db.scalar("SELECT attempt" + where), static_cast<std::int64_t>(c.attempt()));
    EXPECT_EQ(db.scalar("SELECT losses" + where), 1);
  }
}

TEST(FarmReliability, SigtermWorkerHandsBackItsCells) {
  TempDir dir;
  Farm farm(dir);
  farm.start_coordinator();
  Process& leaving = farm.start_worker("leaving");
  farm.start_worker("staying");
  const proto::SubmitReply sub = farm.client().submit(small_catch_job(/*points_first_axis=*/1));
  // Stopped while it holds a cell, so the cell cannot finish before SIGTERM
  // is handled; on SIGCONT the pending SIGTERM is delivered first.
  const std::vector<proto::CellRef> held = freeze_holding_worker(farm, leaving);
  ASSERT_FALSE(held.empty());
  leaving.signal(SIGTERM);
  leaving.signal(SIGCONT);
  // It exits promptly (without finishing its solve) and cleanly.
  const int status = leaving.wait_for(5s);
  ASSERT_NE(status, -1) << "worker did not exit on SIGTERM";
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << leaving.log();
  // Handed back at once: re-queued without waiting for the liveness window and
  // without counting a loss.
  const proto::StatusReply st = farm.status();
  EXPECT_EQ(st.counters().worker_losses(), 0u);
  EXPECT_GE(st.counters().cells_reissued(), held.size());
  EXPECT_TRUE(in_flight_of(st, leaving.pid()).empty());
  ASSERT_TRUE(wait_until([&] { return job_finished(farm, sub.job_id()); }, kJobTimeout));
  expect_complete_table(farm.db, sub.job_id(), sub.n_cells());
  const Db db(farm.db);
  for (const auto& c : held) {
    const std::string where = " FROM cells WHERE cell_id=" + std::to_string(c.cell_id());
    EXPECT_EQ(db.text("SELECT worker" + where), "staying");
    EXPECT_EQ(db.scalar("SELECT losses" + where), 0);
  }
}

TEST(FarmReliability, FrozenWorkerLateResultIsDiscarded) {
  TempDir dir;
  Farm farm(dir);
  farm.start_coordinator();
  Process& frozen = farm.start_worker("frozen");
  farm.start_worker("other");
  const proto::SubmitReply sub = farm.client().submit(small_catch_job());
  const std::vector<proto::CellRef> held = freeze_holding_worker(farm, frozen);
  ASSERT_FALSE(held.empty());
  // Past liveness: the coordinator drops the frozen worker and re-issues.
  ASSERT_TRUE(wait_until([&] { return in_flight_of(farm.status(), frozen.pid()).empty() &&
                                      farm.status().counters().worker_losses() >= 1; },
                         10s));
  frozen.signal(SIGCONT);
  // It finishes its cell and reports with the expired attempt: discarded, counted.
  ASSERT_TRUE(wait_until([&] { return farm.status().counters().late_results_discarded() >= 1; },
                         kJobTimeout))
      << frozen.log();
  ASSERT_TRUE(wait_until([&] { return job_finished(farm, sub.job_id()); }, kJobTimeout));
  expect_complete_table(farm.db, sub.job_id(), 8);
  const Db db(farm.db);
  for (const auto& c : held) {
    // The stored row is not the frozen attempt's.
    EXPECT_NE(db.scalar("SELECT attempt FROM cells WHERE cell_id=" + std::to_string(c.cell_id())),
              static_cast<std::int64_t>(c.attempt()));
  }
  // The worker registered again after its session expired (UNKNOWN_WORKER -> READY).
  EXPECT_TRUE(wait_until([&] {
    const proto::StatusReply s = farm.status();
    for (const auto& w : s.workers()) {
      if (w.pid() == frozen.pid()) return true;
    }
    return false;
  }, 10s));
  EXPECT_GE(farm.status().counters().unknown_worker_messages(), 1u);
}

TEST(FarmReliability, CellThatCrashesWorkersIsMarkedFailedAndJobFinishes) {
  TempDir dir;
  Farm farm(dir);
  farm.start_coordinator({"--max-worker-losses", "3"});
  // Fault injection: every worker kills itself when handed cell 5.
  const std::map<std::string, std::string> crash{{"TRAJLUT_TEST_CRASH_ON_CELL", "5"}};
  farm.start_worker("a", {}, crash);
  farm.start_worker("b", {}, crash);
  const proto::SubmitReply sub = farm.client().submit(small_catch_job());
  // Supervisor (what systemd's Restart= does): replace dead workers.
  int restarts = 0;
  const bool finished = wait_until(
      [&] {
        for (std::size_t i = 0; i < farm.workers.size(); ++i) {
          if (farm.workers[i] && farm.workers[i]->exited()) {
            farm.workers[i].reset();
            ++restarts;
            farm.start_worker("r" + std::to_string(restarts), {}, crash);
          }
        }
        return job_finished(farm, sub.job_id());
      },
      kJobTimeout);
  ASSERT_TRUE(finished) << farm.coordinator->log();
  EXPECT_EQ(restarts, 3);  // one crash per loss, 3 losses then the cell is failed
  const proto::StatusReply st = farm.status(sub.job_id());
  EXPECT_EQ(job_of(st, sub.job_id()).failed(), 1u);
  EXPECT_EQ(job_of(st, sub.job_id()).done(), 7u);
  EXPECT_EQ(st.counters().cells_abandoned(), 1u);
  expect_complete_table(farm.db, sub.job_id(), 8);
  const Db db(farm.db);
  const auto row = db.rows("SELECT state, status, losses, reason FROM cells WHERE cell_id=5")[0];
  EXPECT_EQ(row[0], "failed");
  EXPECT_EQ(row[1], "failed");
  EXPECT_EQ(row[2], "3");
  EXPECT_NE(row[3].find("abandoned"), std::string::npos) << row[3];
  EXPECT_EQ(db.scalar("SELECT count(*) FROM cells WHERE state='done' AND losses=0"), 7);
}

TEST(FarmReliability, Kill9CoordinatorRestartKeepsCommittedResults) {
  TempDir dir;
  Farm farm(dir);
  farm.start_coordinator();
  const int port = std::stoi(farm.endpoint.substr(farm.endpoint.rfind(':') + 1));
  farm.start_worker("w1");
  farm.start_worker("w2");
  const proto::SubmitReply sub = farm.client().submit(small_catch_job());
  // Crash once some results are committed and others are in flight.
  ASSERT_TRUE(wait_until([&] {
    const auto j = job_of(farm.status(sub.job_id()), sub.job_id());
    return j.done() >= 2 && j.leased() >= 1 && j.done() < 7;
  }, kJobTimeout));
  farm.coordinator->signal(SIGKILL);
  ASSERT_NE(farm.coordinator->wait_for(5s), -1);
  std::vector<std::vector<std::string>> committed;
  std::int64_t leased_at_crash = 0;
  {
    const Db db(farm.db);
    committed = db.rows("SELECT cell_id, attempt, worker, stored_at, cost FROM cells "
                        "WHERE state='done' ORDER BY cell_id");
    leased_at_crash = db.scalar("SELECT count(*) FROM cells WHERE state='leased'");
  }
  ASSERT_GE(committed.size(), 2u);
  EXPECT_GE(leased_at_crash, 1);
  // Same port, same file: the workers reconnect on their own.
  farm.start_coordinator({}, port);
  EXPECT_NE(farm.coordinator->log().find("pending again"), std::string::npos);
  ASSERT_TRUE(wait_until([&] { return job_finished(farm, sub.job_id()); }, kJobTimeout))
      << farm.coordinator->log();
  const proto::StatusReply st = farm.status();
  EXPECT_EQ(st.workers_size(), 2);  // both reconnected
  // Only the cells not committed before the crash were solved after it.
  EXPECT_EQ(st.counters().results_stored(), 8u - committed.size());
  expect_complete_table(farm.db, sub.job_id(), 8);
  const Db db(farm.db);
  for (const auto& c : committed) {
    // Not recomputed: the very same stored row.
    const auto now = db.rows("SELECT cell_id, attempt, worker, stored_at, cost FROM cells "
                             "WHERE cell_id=" + c[0])[0];
    EXPECT_EQ(now, c);
  }
}

// Raw peer for sending bad input.
struct RawPeer {
  zmq::context_t ctx{1};
  zmq::socket_t s{ctx, zmq::socket_type::dealer};
  explicit RawPeer(const std::string& endpoint) {
    s.set(zmq::sockopt::linger, 0);
    s.connect(endpoint);
  }
  proto::Envelope exchange(const std::vector<std::string>& frames) {
    std::vector<zmq::const_buffer> parts;
    for (const auto& f : frames) parts.push_back(zmq::buffer(f));
    zmq::send_multipart(s, parts);
    zmq::pollitem_t item{s.handle(), 0, ZMQ_POLLIN, 0};
    zmq::poll(&item, 1, std::chrono::milliseconds(5000));
    proto::Envelope env;
    if (item.revents & ZMQ_POLLIN) {
      zmq::message_t m;
      [[maybe_unused]] const auto received = s.recv(m);
      env.ParseFromArray(m.data(), static_cast<int>(m.size()));
    }
    return env;
  }
};

TEST(FarmRobustness, BadInputIsRejectedAndCountedWhileAJobRuns) {
  TempDir dir;
  Farm farm(dir);
  constexpr int kMaxBytes = 1 << 20;
  farm.start_coordinator({"--max-message-bytes", std::to_string(kMaxBytes)});
  farm.start_worker("w1");
  const proto::SubmitReply sub = farm.client().submit(small_catch_job());
  ASSERT_TRUE(wait_until([&] { return job_of(farm.status(), sub.job_id()).leased() >= 1; }, 30s));

  RawPeer peer(farm.endpoint);
  // 1. Garbage bytes.
  EXPECT_EQ(peer.exchange({"\xff\xff\xff\xff garbage"}).error().code(), proto::ERROR_MALFORMED);
  // 2. A truncated protobuf: a Result cut inside its packed arrays.
  proto::Envelope result;
  result.mutable_result()->set_job_id(1);
  result.mutable_result()->mutable_result()->mutable_q_via()->Resize(100, 0.5);
  std::string bytes = proto::encode(result);
  bytes.resize(bytes.size() / 2);
  ASSERT_FALSE(proto::Envelope().ParseFromString(bytes));  // precondition: really unparsable
  EXPECT_EQ(peer.exchange({bytes}).error().code(), proto::ERROR_MALFORMED);
  // 3. Oversized: a valid envelope above the limit.
  proto::Envelope big;
  big.mutable_ready()->set_worker_name(std::string(kMaxBytes + 1000, 'x'));
  EXPECT_EQ(peer.exchange({proto::encode(big)}).error().code(), proto::ERROR_OVERSIZED);
  // 4. Unknown command: version 1 and a body field number this protocol lacks (99).
  const std::string unknown = std::string("\x08\x01", 2) + std::string("\x9a\x06\x00", 3);
  EXPECT_EQ(peer.exchange({unknown}).error().code(), proto::ERROR_UNKNOWN_COMMAND);
  // 5. Wrong protocol version.
  proto::Envelope v7;
  v7.mutable_heartbeat();
  std::string v7_bytes = proto::encode(v7);
  v7.set_protocol_version(7);
  v7.SerializeToString(&v7_bytes);
  const proto::Envelope v7_reply = peer.exchange({v7_bytes});
  EXPECT_EQ(v7_reply.error().code(), proto::ERROR_VERSION_MISMATCH);
  EXPECT_NE(v7_reply.error().reason().find("7"), std::string::npos);
  // 6. Two payload frames.
  proto::Envelope hb;
  hb.mutable_heartbeat();
  const std::string hb_bytes = proto::encode(hb);
  EXPECT_EQ(peer.exchange({hb_bytes, hb_bytes}).error().code(), proto::ERROR_MALFORMED);
  // 7. Worker traffic from a peer that never sent READY.
  EXPECT_EQ(peer.exchange({hb_bytes}).error().code(), proto::ERROR_UNKNOWN_WORKER);
  // 8. A worker of another planner version (its results would mix with this
  //    build's in one table): refused, naming both versions, not registered.
  proto::Envelope old_planner;
  proto::Ready* ready = old_planner.mutable_ready();
  ready->set_worker_name("old-build");
  ready->set_solver_slots(1);
  ready->set_planner_version(kPlannerVersion - 1);
  const proto::Envelope old_reply = peer.exchange({proto::encode(old_planner)});
  EXPECT_EQ(old_reply.error().code(), proto::ERROR_VERSION_MISMATCH);
  EXPECT_NE(old_reply.error().reason().find("planner version " + std::to_string(kPlannerVersion - 1)),
            std::string::npos) << old_reply.error().reason();
  EXPECT_NE(old_reply.error().reason().find("coordinator's is " + std::to_string(kPlannerVersion)), std::string::npos);
  EXPECT_EQ(peer.exchange({hb_bytes}).error().code(), proto::ERROR_UNKNOWN_WORKER);
  // ... and one from a build that sends no planner version at all.
  ready->clear_planner_version();
  const proto::Envelope unversioned = peer.exchange({proto::encode(old_planner)});
  EXPECT_EQ(unversioned.error().code(), proto::ERROR_VERSION_MISMATCH);
  EXPECT_NE(unversioned.error().reason().find("no planner version"), std::string::npos) << unversioned.error().reason();

  const proto::Counters c = farm.status().counters();
  EXPECT_EQ(c.malformed_messages(), 2u);
  EXPECT_EQ(c.oversized_messages(), 1u);
  EXPECT_EQ(c.unknown_commands(), 1u);
  EXPECT_EQ(c.version_mismatches(), 3u);
  EXPECT_EQ(c.malformed_frames(), 1u);
  EXPECT_EQ(c.unknown_worker_messages(), 2u);
  // A bad job is refused with the field named, and nothing is written.
  proto::JobSpec bad = small_catch_job();
  bad.mutable_grid()->add_points(2);  // one count too many
  try {
    farm.client().submit(bad);
    ADD_FAILURE() << "bad job accepted";
  } catch (const coordinator::ClientError& e) {
    EXPECT_EQ(e.code(), proto::ERROR_BAD_JOB);
    EXPECT_NE(std::string(e.what()).find("grid.points"), std::string::npos) << e.what();
  }
  // The job kept running and finishes normally.
  ASSERT_TRUE(wait_until([&] { return job_finished(farm, sub.job_id()); }, kJobTimeout));
  expect_complete_table(farm.db, sub.job_id(), 8);
  const Db db(farm.db);
  EXPECT_EQ(db.scalar("SELECT count(*) FROM jobs"), 1);

  // One single-thread worker: cells were solved strictly one after another in
  // the coordinator's order (corner BFS: rank = sum of grid indices, which on
  // the 2x2x2 grid is the popcount of the cell id; ties by id), so the seeds
  // each cell got are exactly its converged neighbours (id xor 1, 2, 4) that
  // come earlier in that order.
  std::vector<std::string> status(8);
  std::vector<int> n_seeds(8);
  for (const auto& row : db.rows("SELECT cell_id, status, n_seeds FROM cells ORDER BY cell_id")) {
    status[std::stoi(row[0])] = row[1];
    n_seeds[std::stoi(row[0])] = std::stoi(row[2]);
  }
  const auto rank = [](int c) { return (c & 1) + ((c >> 1) & 1) + ((c >> 2) & 1); };
  const auto before = [&](int a, int b) { return std::make_pair(rank(a), a) < std::make_pair(rank(b), b); };
  for (int c = 0; c < 8; ++c) {
    int expected = 0;
    for (const int bit : {1, 2, 4}) {
      const int n = c ^ bit;
      if (before(n, c) && status[n] == "converged") ++expected;
    }
    EXPECT_EQ(n_seeds[c], expected) << "cell " << c;
  }
}

// The coordinator's extrapolated seeds: on a line of three cells of
// capture.yaml (rx with 3 points, the other axes at their lower bounds; all
// three converge) one single-thread worker gets them in order, so cell 2 is
// sent the extrapolation 2 x(1) - x(0) and its neighbour 1 (n_seeds 2), and
// with --no-extrapolated-seeds only the neighbour (n_seeds 1).
TEST(FarmSeeds, CellTwoStepsAlongAnAxisAlsoGetsTheExtrapolation) {
  for (const bool extrapolate : {true, false}) {
    SCOPED_TRACE(extrapolate ? "extrapolated seeds" : "--no-extrapolated-seeds");
    TempDir dir;
    Farm farm(dir);
    farm.start_coordinator(extrapolate ? std::vector<std::string>{} : std::vector<std::string>{"--no-extrapolated-seeds"});
    farm.start_worker("w1");
    // Single pass: the stored rows are the first pass's (no refinement replaces them).
    proto::JobSpec spec = coordinator::make_job_spec(source_dir() + "/examples/capture.yaml", {3, 1, 1, 1, 1, 1});
    spec.set_table(proto::TABLE_SINGLE_PASS);
    const proto::SubmitReply sub = farm.client().submit(spec);
    ASSERT_TRUE(wait_until([&] { return job_finished(farm, sub.job_id()); }, kJobTimeout));
    expect_complete_table(farm.db, sub.job_id(), 3);
    const Db db(farm.db);
    std::vector<std::string> status(3);
    std::vector<int> n_seeds(3);
    for (const auto& row : db.rows("SELECT cell_id, status, n_seeds FROM cells ORDER BY cell_id")) {
      status[std::stoi(row[0])] = row[1];
      n_seeds[std::stoi(row[0])] = std::stoi(row[2]);
    }
    // Cells 0 and 1 converge (checked with `trajlut solve`): without them there is nothing to extrapolate.
    ASSERT_EQ(status[0], "converged");
    ASSERT_EQ(status[1], "converged");
    EXPECT_EQ(n_seeds[0], 0);
    EXPECT_EQ(n_seeds[1], 1);
    EXPECT_EQ(n_seeds[2], extrapolate ? 2 : 1);
  }
}

TEST(FarmSecurity, CurveRefusesWorkerWithoutAllowedKey) {
  TempDir dir;
  const auto server = proto::generate_curve_keypair();
  const auto allowed = proto::generate_curve_keypair();
  const auto stranger = proto::generate_curve_keypair();
  proto::write_curve_keypair(server, dir.file("server"));
  proto::write_curve_keypair(allowed, dir.file("allowed"));
  proto::write_curve_keypair(stranger, dir.file("stranger"));
  {
    std::ofstream allow(dir.file("allow.list"));
    allow << "# workers and clients\n" << allowed.public_z85 << "\n";
  }
  Farm farm(dir);
  farm.start_coordinator({"--force-curve", "--curve-secret-key", dir.file("server.key"),
                          "--curve-allow", dir.file("allow.list")});
  const std::vector<std::string> curve_allowed{"--curve-server-key", dir.file("server.pub"),
                                               "--curve-secret-key", dir.file("allowed.key")};
  const std::vector<std::string> curve_stranger{"--curve-server-key", dir.file("server.pub"),
                                                "--curve-secret-key", dir.file("stranger.key")};
  farm.start_worker("stranger", curve_stranger);
  farm.start_worker("trusted", curve_allowed);
  coordinator::ClientConfig cc;
  cc.curve_server_key_file = dir.file("server.pub");
  cc.curve_secret_key_file = dir.file("allowed.key");
  // 1x2x2 = 4 cells: the point is who may connect, not the table.
  const proto::SubmitReply sub = farm.client(cc).submit(small_catch_job(/*points_first_axis=*/1));
  ASSERT_TRUE(wait_until([&] {
    return job_of(farm.client(cc).status(sub.job_id()), sub.job_id()).state() == "done";
  }, kJobTimeout));
  const proto::StatusReply st = farm.client(cc).status();
  ASSERT_EQ(st.workers_size(), 1);
  EXPECT_EQ(st.workers(0).worker_name(), "trusted");
  EXPECT_GE(st.counters().curve_refused(), 1u);
  const Db db(farm.db);
  EXPECT_EQ(db.scalar("SELECT count(*) FROM cells WHERE worker='trusted'"), sub.n_cells());
  // A client without keys gets no answer at all (the handshake never completes).
  coordinator::ClientConfig plain;
  plain.timeout = 500ms;
  EXPECT_THROW(farm.client(plain).status(), coordinator::ClientError);
}

TEST(FarmSecurity, NonLoopbackBindWithoutCurveRefusesToStart) {
  TempDir dir;
  Process p(coordinator_bin(), {"--endpoint", "tcp://0.0.0.0:0", "--db", dir.file("t.sqlite")},
            dir.file("refused.log"));
  const int status = p.wait_for(10s);
  ASSERT_NE(status, -1);
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) != 0);
  EXPECT_NE(p.log().find("without CURVE"), std::string::npos) << p.log();
}

// A worker asked for a GPU it cannot use stops with a message naming the
// device and the count, instead of solving on the CPU (no silent fallback);
// --gpu with --cpu is refused at parsing.  Device 999 exists on no machine
// this runs on, so the test means the same with and without a GPU.
TEST(FarmWorkerDevice, UnusableGpuIndexIsAnErrorNotACpuFallback) {
  TempDir dir;
  Process gpu(worker_bin(), {"--endpoint", "tcp://127.0.0.1:1", "--gpu", "999"}, dir.file("gpu.log"));
  int status = gpu.wait_for(10s);
  ASSERT_NE(status, -1) << "worker with --gpu 999 kept running: " << gpu.log();
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) != 0);
  EXPECT_NE(gpu.log().find("CUDA device 999 requested"), std::string::npos) << gpu.log();
  EXPECT_EQ(gpu.log().find("backend cpu"), std::string::npos) << gpu.log();

  Process both(worker_bin(), {"--endpoint", "tcp://127.0.0.1:1", "--gpu", "0", "--cpu"}, dir.file("both.log"));
  status = both.wait_for(10s);
  ASSERT_NE(status, -1) << both.log();
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) != 0);
  EXPECT_NE(both.log().find("--cpu"), std::string::npos) << both.log();
}

// The coordinator refuses a file that is not a trajlut table, or one written by
// a newer schema, with a clear message, and leaves it untouched.
// A resume asked for does not pick up a job of the same scenario and grid
// started by another planner version (here: a job row as builds before
// planner versions wrote it, hash version 0): a new job starts, the reply's
// note names the old one, whose rows stay; the next resume finds the new one.
TEST(FarmStore, ResumeNeverMixesPlannerVersions) {
  TempDir dir;
  Farm farm(dir);
  farm.start_coordinator();
  const int port = std::stoi(farm.endpoint.substr(farm.endpoint.rfind(':') + 1));
  proto::JobSpec spec = small_catch_job();
  spec.set_resume_existing(true);
  const proto::SubmitReply first = farm.client().submit(spec);
  EXPECT_FALSE(first.resumed());
  EXPECT_EQ(first.note(), "");
  farm.coordinator->signal(SIGTERM);
  ASSERT_NE(farm.coordinator->wait_for(10s), -1);
  {
    sqlite3* db = nullptr;
    ASSERT_EQ(sqlite3_open(farm.db.c_str(), &db), SQLITE_OK);
    const std::string sql = "UPDATE jobs SET spec_hash='" + coordinator::spec_hash(spec, 0) +
                            "' WHERE job_id=" + std::to_string(first.job_id());
    EXPECT_EQ(sqlite3_exec(db, sql.c_str(), nullptr, nullptr, nullptr), SQLITE_OK);
    EXPECT_EQ(sqlite3_changes(db), 1);
    sqlite3_close(db);
  }
  farm.start_coordinator({}, port);
  const proto::SubmitReply second = farm.client().submit(spec);
  EXPECT_FALSE(second.resumed());
  EXPECT_NE(second.job_id(), first.job_id());
  EXPECT_NE(second.note().find("job " + std::to_string(first.job_id()) + " has the same scenario and grid"),
            std::string::npos) << second.note();
  const proto::SubmitReply third = farm.client().submit(spec);
  EXPECT_TRUE(third.resumed());
  EXPECT_EQ(third.job_id(), second.job_id());
  EXPECT_EQ(third.note(), "");
  const Db db(farm.db);
  EXPECT_EQ(db.scalar("SELECT count(*) FROM jobs"), 2);
  EXPECT_EQ(db.scalar("SELECT count(*) FROM cells WHERE job_id=" + std::to_string(first.job_id())), 8);
}

TEST(FarmStore, RefusesForeignOrNewerDatabase) {
  TempDir dir;
  const auto refuses = [&](const std::string& db, const std::string& expect) {
    Process p(coordinator_bin(), {"--endpoint", "tcp://127.0.0.1:*", "--db", db},
              db + ".log");
    const int status = p.wait_for(10s);
    ASSERT_NE(status, -1) << "coordinator started on " << db;
    EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) != 0);
    EXPECT_NE(p.log().find(expect), std::string::npos) << p.log();
  };
  const auto make = [&](const std::string& name, const char* sql) {
    sqlite3* db = nullptr;
    const std::string path = dir.file(name);
    sqlite3_open(path.c_str(), &db);
    sqlite3_exec(db, sql, nullptr, nullptr, nullptr);
    sqlite3_close(db);
    return path;
  };
  const std::string foreign = make("foreign.sqlite", "CREATE TABLE notes (x TEXT);");
  refuses(foreign, "not a trajlut table");
  EXPECT_EQ(Db(foreign).scalar("SELECT count(*) FROM sqlite_master"), 1);  // untouched
  // application_id 'TLUT' = 1414288724 with a future schema version.
  const std::string newer = make("newer.sqlite",
                                 "PRAGMA application_id=1414288724; PRAGMA user_version=99; "
                                 "CREATE TABLE jobs (x);");
  refuses(newer, "newer than this build");
  EXPECT_EQ(Db(newer).scalar("PRAGMA user_version"), 99);
  EXPECT_EQ(Db(foreign).text("PRAGMA journal_mode"), "delete");  // not even switched to WAL
  EXPECT_EQ(Db(newer).text("PRAGMA journal_mode"), "delete");
}

// A schema-1 file (cells.status without 'feasible') is migrated in place when
// the store opens it: its rows kept, the version raised, 'feasible' accepted.
TEST(FarmStore, MigratesSchemaOneKeepingRows) {
  TempDir dir;
  const std::string path = dir.file("v1.sqlite");
  const std::string v1 = test_support::kSchemaV1Sql;
  {
    sqlite3* db = nullptr;
    ASSERT_EQ(sqlite3_open(path.c_str(), &db), SQLITE_OK);
    const std::string sql =
        v1 + "PRAGMA application_id=1414288724; PRAGMA user_version=1;"
             "INSERT INTO jobs VALUES (1, 'j', 'running', 'h', 's', 'y', 1, 2, 0, NULL);"
             "INSERT INTO cells (job_id, cell_id, params, state, status, cost) "
             "VALUES (1, 0, '[0]', 'done', 'converged', 2.5), (1, 1, '[1]', 'pending', NULL, NULL);";
    ASSERT_EQ(sqlite3_exec(db, sql.c_str(), nullptr, nullptr, nullptr), SQLITE_OK) << sqlite3_errmsg(db);
    EXPECT_NE(sqlite3_exec(db, "UPDATE cells SET status='feasible' WHERE cell_id=1", nullptr, nullptr, nullptr),
              SQLITE_OK);  // schema 1 refuses the new status
    sqlite3_close(db);
  }
  { const store::Store opened(path); }
  const Db db(path);
  EXPECT_EQ(db.scalar("PRAGMA user_version"), store::kSchemaVersion);
  EXPECT_EQ(db.scalar("SELECT count(*) FROM cells"), 2);
  EXPECT_EQ(db.text("SELECT status FROM cells WHERE cell_id=0"), "converged");
  EXPECT_EQ(db.scalar("SELECT count(*) FROM sqlite_master WHERE name='cells_by_state'"), 1);
  sqlite3* raw = nullptr;
  ASSERT_EQ(sqlite3_open(path.c_str(), &raw), SQLITE_OK);
  EXPECT_EQ(sqlite3_exec(raw, "UPDATE cells SET status='feasible' WHERE cell_id=1", nullptr, nullptr, nullptr),
            SQLITE_OK) << sqlite3_errmsg(raw);
  sqlite3_close(raw);
}

}  // namespace
}  // namespace trajlut::farm_test
