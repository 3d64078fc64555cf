// Fault injection: what an operator types and what a peer sends never destroys or corrupts
// a table.  Real daemons on loopback, raw DEALER peers for forged traffic; after each case
// the table's rows and PRAGMA integrity_check are checked.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <limits>
#include <memory>
#include <string>
#include <vector>
#include <zmq.hpp>
#include <zmq_addon.hpp>

#include "farm_harness.h"
#include "trajlut/common/cell_result.h"
#include "trajlut/common/json.h"
#include "trajlut/common/scenario.h"
#include "trajlut/coordinator/client.h"
#include "trajlut/proto/wire.h"

namespace trajlut::farm_test {
namespace {

using namespace std::chrono_literals;

const std::string kTrajlut = TRAJLUT_BIN;

// A peer that speaks the worker protocol by hand.
struct FakeWorker {
  zmq::context_t ctx{1};
  zmq::socket_t s{ctx, zmq::socket_type::dealer};
  explicit FakeWorker(const std::string& endpoint) {
    s.set(zmq::sockopt::linger, 0);
    s.connect(endpoint);
  }
  void send(proto::Envelope env) {
    const std::string bytes = proto::encode(env);
    s.send(zmq::buffer(bytes), zmq::send_flags::none);
  }
  // The next message other than a heartbeat, within `timeout`; an empty envelope if none.
  // Once registered it heartbeats meanwhile: it is silent only when the test stops listening.
  proto::Envelope receive(std::chrono::milliseconds timeout = 5000ms) {
    const auto end = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < end) {
      if (registered) heartbeat();
      zmq::pollitem_t item{s.handle(), 0, ZMQ_POLLIN, 0};
      zmq::poll(&item, 1, 50ms);
      if (!(item.revents & ZMQ_POLLIN)) continue;
      zmq::message_t m;
      [[maybe_unused]] const auto received = s.recv(m);
      proto::Envelope env;
      env.ParseFromArray(m.data(), static_cast<int>(m.size()));
      if (!env.has_heartbeat()) return env;
    }
    return {};
  }
  bool registered = false;
  void ready(const std::string& name, int slots = 1) {
    registered = true;
    proto::Envelope env;
    proto::Ready* r = env.mutable_ready();
    r->set_worker_name(name);
    r->set_backend("cpu");
    r->set_solver_slots(slots);
    r->set_planner_version(kPlannerVersion);
    send(env);
  }
  void request(int credits) {
    proto::Envelope env;
    env.mutable_request()->set_credits(credits);
    send(env);
  }
  void heartbeat() {
    proto::Envelope env;
    env.mutable_heartbeat();
    send(env);
  }
  // READY, REQUEST 1, and the CELL it is given.
  proto::Cell take_cell(const std::string& name) {
    ready(name);
    request(1);
    const proto::Envelope env = receive();
    EXPECT_TRUE(env.has_cell()) << env.ShortDebugString();
    return env.cell();
  }
};

void expect_intact(const std::string& db_path) {
  const Db db(db_path);
  EXPECT_EQ(db.text("PRAGMA integrity_check"), "ok") << db_path;
}

// ---- one coordinator per database ------------------------------------------------------

TEST(FaultSingleWriter, SecondCoordinatorAndRunAreRefusedAndTheFirstKeepsItsLeases) {
  TempDir dir;
  Farm farm(dir);
  farm.start_coordinator();
  const proto::SubmitReply sub = farm.client().submit(small_catch_job());
  FakeWorker peer(farm.endpoint);
  const proto::Cell cell = peer.take_cell("holder");
  ASSERT_EQ(cell.attempt(), 1u);
  const std::string holder = "(pid " + std::to_string(farm.coordinator->pid()) + ")";
  const std::string port = farm.endpoint.substr(farm.endpoint.rfind(':') + 1);

  // Another port, the same port (which it could not bind either), and `trajlut run`.
  const std::vector<std::vector<std::string>> intruders = {
      {coordinator_bin(), "--endpoint", "tcp://127.0.0.1:*", "--db", farm.db},
      {coordinator_bin(), "--endpoint", "tcp://127.0.0.1:" + port, "--db", farm.db},
      {kTrajlut, "run", source_dir() + "/examples/catch.yaml", "--db", farm.db, "--cpu",
       "--grid-points", "2"},
  };
  for (std::size_t i = 0; i < intruders.size(); ++i) {
    SCOPED_TRACE(intruders[i][0] + " " + intruders[i][1]);
    const std::vector<std::string> args(intruders[i].begin() + 1, intruders[i].end());
    Process second(intruders[i][0], args, dir.file("intruder-" + std::to_string(i) + ".log"));
    int status = -1;
    // The holder's peer keeps its lease alive meanwhile.
    ASSERT_TRUE(wait_until([&] { peer.heartbeat(); return second.exited(&status); }, 30s))
        << second.log();
    ASSERT_TRUE(WIFEXITED(status));
    EXPECT_EQ(WEXITSTATUS(status), 1) << second.log();
    EXPECT_NE(second.log().find("database '" + farm.db + "' is in use by another coordinator " + holder),
              std::string::npos)
        << second.log();
  }

  // The first coordinator still runs, answers, and its lease is as it wrote it.
  EXPECT_FALSE(farm.coordinator->exited()) << farm.coordinator->log();
  const proto::StatusReply st = farm.status(sub.job_id());
  ASSERT_EQ(st.jobs_size(), 1);
  EXPECT_EQ(st.jobs(0).leased(), 1u);
  EXPECT_EQ(st.jobs(0).n_cells(), 8u);
  const Db db(farm.db);
  EXPECT_EQ(db.scalar("SELECT count(*) FROM jobs"), 1);
  EXPECT_EQ(db.scalar("SELECT count(*) FROM cells"), 8);
  EXPECT_EQ(db.rows("SELECT cell_id, state, attempts FROM cells WHERE state!='pending'"),
            (std::vector<std::vector<std::string>>{{std::to_string(cell.cell_id()), "leased", "1"}}));
  expect_intact(farm.db);
}

TEST(FaultSingleWriter, TheLockIsReleasedWhenTheCoordinatorStops) {
  TempDir dir;
  Farm farm(dir);
  farm.start_coordinator();
  farm.client().submit(small_catch_job());
  farm.coordinator->signal(SIGKILL);
  ASSERT_NE(farm.coordinator->wait_for(10s), -1);
  // The kernel drops a flock with its holder: a restart needs no stale-lock cleanup.
  farm.start_coordinator();
  EXPECT_EQ(farm.status().jobs_size(), 1);
  expect_intact(farm.db);
}


// ---- results checked against the job ----------------------------------------------------

const proto::JobStatus& only_job(const proto::StatusReply& s) {
  EXPECT_EQ(s.jobs_size(), 1);
  return s.jobs(0);
}

TEST(FaultResults, ForgedResultsAreRejectedCountedAndTheirCellsSolvedLater) {
  TempDir dir;
  Farm farm(dir);
  farm.start_coordinator();
  const proto::SubmitReply sub = farm.client().submit(small_catch_job());
  const trajlut::Scenario scenario = trajlut::load_scenario(source_dir() + "/examples/catch.yaml");
  const int nj = scenario.robot.n_joints();
  const int nc = scenario.n_ctrl;
  const int nv = scenario.n_via;
  ASSERT_EQ(scenario.robot.base_type(), BaseType::kFixed);

  // A result of the job's shape that a solver could have produced.
  const auto plausible = [&] {
    proto::CellResult r;
    r.set_status(proto::CELL_CONVERGED);
    r.set_cost(1.5);
    r.set_t(2.0);
    r.set_n_joints(nj);
    r.set_n_ctrl(nc);
    r.set_n_via(nv);
    r.mutable_coefficients()->Resize(nj * nc, 0.25);
    for (int k = 0; k < nv; ++k) r.add_t_via(2.0 * k / (nv - 1));
    r.mutable_q_via()->Resize(nv * nj, 0.5);
    return r;
  };
  struct Forgery {
    std::string what, expected_reason;
    proto::CellResult result;
  };
  std::vector<Forgery> forgeries;
  {
    proto::CellResult empty;  // "converged" with no trajectory at all
    empty.set_status(proto::CELL_CONVERGED);
    forgeries.push_back({"empty arrays", "n_joints: 0, the job's is " + std::to_string(nj), empty});
  }
  {
    proto::CellResult r = plausible();
    r.clear_q_via();
    r.clear_t_via();
    r.clear_coefficients();
    forgeries.push_back({"right sizes declared, no arrays", "coefficients: 0 values", r});
  }
  {
    proto::CellResult r = plausible();
    r.set_t(std::numeric_limits<double>::quiet_NaN());
    r.set_cost(std::numeric_limits<double>::quiet_NaN());
    forgeries.push_back({"NaN T and cost", "T: nan is not a duration", r});
  }
  {
    proto::CellResult r = plausible();
    r.set_cost(std::numeric_limits<double>::infinity());
    forgeries.push_back({"infinite cost", "cost: not finite", r});
  }
  {
    proto::CellResult r = plausible();  // 7 x 200,000 coefficients, self-consistent
    r.set_n_joints(7);
    r.set_n_ctrl(200000);
    r.mutable_coefficients()->Resize(7 * 200000, 0.125);
    r.mutable_q_via()->Resize(nv * 7, 0.5);
    forgeries.push_back({"huge spline", "n_ctrl: 200000", r});
  }
  {
    proto::CellResult r = plausible();
    r.set_max_violation(-1);
    forgeries.push_back({"negative violation", "max_violation", r});
  }

  FakeWorker peer(farm.endpoint);
  peer.ready("forger");
  for (std::size_t i = 0; i < forgeries.size(); ++i) {
    SCOPED_TRACE(forgeries[i].what);
    peer.request(1);
    const proto::Envelope cell = peer.receive();
    ASSERT_TRUE(cell.has_cell()) << cell.ShortDebugString();
    proto::Envelope res;
    res.mutable_result()->set_job_id(cell.cell().job_id());
    res.mutable_result()->set_cell_id(cell.cell().cell_id());
    res.mutable_result()->set_attempt(cell.cell().attempt());
    *res.mutable_result()->mutable_result() = forgeries[i].result;
    peer.send(res);
    const proto::Envelope reply = peer.receive();
    EXPECT_EQ(reply.error().code(), proto::ERROR_INVALID_RESULT) << reply.ShortDebugString();
    EXPECT_NE(reply.error().reason().find(forgeries[i].expected_reason), std::string::npos)
        << reply.error().reason();
    // Nothing stored, the cell is pending again, the counter says why.
    const proto::StatusReply st = farm.status(sub.job_id());
    EXPECT_EQ(st.counters().invalid_results(), i + 1);
    EXPECT_EQ(only_job(st).done(), 0u);
    EXPECT_EQ(only_job(st).leased(), 0u);
    const Db db(farm.db);
    EXPECT_EQ(db.scalar("SELECT count(*) FROM cells WHERE state!='pending' OR status IS NOT NULL"), 0);
  }
  expect_intact(farm.db);

  // Real workers then solve every cell, the forged ones included.
  farm.start_worker("w1");
  ASSERT_TRUE(wait_until([&] { return only_job(farm.status(sub.job_id())).state() == "done"; }, 120s))
      << farm.workers.back()->log();
  const Db db(farm.db);
  EXPECT_EQ(db.scalar("SELECT count(*) FROM cells WHERE state='done'"), 8);
  EXPECT_EQ(db.scalar("SELECT count(*) FROM cells WHERE worker='forger'"), 0);
  EXPECT_EQ(db.scalar("SELECT count(*) FROM cells WHERE status='converged' AND "
                      "(T IS NULL OR T<=0 OR json_array_length(coefficients)!=" +
                      std::to_string(nj * nc) + ")"),
            0);
  expect_intact(farm.db);
}

// ---- operator input ----------------------------------------------------------------------

TEST(FaultOperator, LocalhostEndpointBindsLoopback) {
  TempDir dir;
  Process coord(coordinator_bin(), {"--endpoint", "tcp://localhost:*", "--db", dir.file("t.sqlite")},
                dir.file("coordinator.log"));
  std::string endpoint;
  ASSERT_TRUE(wait_until(
      [&] {
        const std::string log = coord.log();
        const auto at = log.find("endpoint tcp://127.0.0.1:");
        if (at != std::string::npos) endpoint = log.substr(at + 9, log.find('\n', at) - at - 9);
        return !endpoint.empty() || coord.exited();
      },
      20s));
  ASSERT_FALSE(endpoint.empty()) << coord.log();
  coordinator::ClientConfig c;
  c.endpoint = endpoint;
  EXPECT_EQ(coordinator::ControlClient(c).status().jobs_size(), 0);
  expect_intact(dir.file("t.sqlite"));
}

// ---- admission: lease limits ----------------------------------------------------------

TEST(FaultAdmission, APeerClaimingThousandsOfSlotsHoldsOnlyItsInitialLeases) {
  TempDir dir;
  Farm farm(dir);
  farm.start_coordinator();
  const proto::SubmitReply sub = farm.client().submit(small_catch_job());
  FakeWorker greedy(farm.endpoint);
  greedy.ready("greedy", 4096);
  greedy.request(8192);
  ASSERT_TRUE(wait_until([&] { return only_job(farm.status(sub.job_id())).leased() >= 4; }, 20s));
  // A later status (a later loop iteration, after any dispatch) still shows the limit.
  EXPECT_EQ(only_job(farm.status(sub.job_id())).leased(), 4u);
  EXPECT_EQ(only_job(farm.status(sub.job_id())).pending(), 4u);
  int cells = 0;
  while (greedy.receive(500ms).has_cell()) ++cells;
  EXPECT_EQ(cells, 4);
  // READY again resets its credits, not its leases: asking again gets nothing more.
  greedy.ready("greedy", 4096);
  greedy.request(16);
  EXPECT_FALSE(greedy.receive(500ms).has_cell());
  EXPECT_EQ(only_job(farm.status(sub.job_id())).leased(), 4u);
  // Over two per declared slot, counting the cells it holds, is refused.
  greedy.request(8192 - 4 - 16 + 1);
  EXPECT_EQ(greedy.receive().error().code(), proto::ERROR_MALFORMED);
  {
    const Db db(farm.db);
    EXPECT_EQ(db.scalar("SELECT count(*) FROM cells WHERE state='leased'"), 4);
  }
  // A real worker finishes the job (the silent peer's cells come back when it is lost).
  farm.start_worker("w1");
  ASSERT_TRUE(wait_until([&] { return only_job(farm.status(sub.job_id())).state() == "done"; }, 120s));
  const Db db(farm.db);
  EXPECT_EQ(db.scalar("SELECT count(*) FROM cells WHERE state='done'"), 8);
  EXPECT_EQ(db.scalar("SELECT count(*) FROM cells WHERE worker='greedy'"), 0);
  expect_intact(farm.db);
}

// ---- large submits do not stall the loop ------------------------------------------------

// examples/catch.yaml on a 100 x 100 x 100 grid: 10^6 cells.
proto::JobSpec million_cell_job() {
  const std::string path = source_dir() + "/examples/catch.yaml";
  std::vector<int> points(trajlut::load_scenario(path).axes.size(), 1);
  for (std::size_t i = 0; i < 3; ++i) points[i] = 100;
  return coordinator::make_job_spec(path, points);
}

// Sends SUBMIT from a raw peer and counts the STATUS replies another client gets before
// the SUBMIT_REPLY arrives (at most `max_status`); returns that count.
int status_replies_while_submitting(Farm& farm, FakeWorker& submitter, const proto::JobSpec& spec,
                                    int max_status, proto::Envelope* reply) {
  proto::Envelope env;
  *env.mutable_submit()->mutable_spec() = spec;
  submitter.send(env);
  int answered = 0;
  while (answered < max_status) {
    zmq::pollitem_t item{submitter.s.handle(), 0, ZMQ_POLLIN, 0};
    zmq::poll(&item, 1, 0ms);
    if (item.revents & ZMQ_POLLIN) break;
    // The job appears once all its cells are stored, with its SUBMIT_REPLY (same flush).
    if (farm.status().jobs_size() != 0) break;
    ++answered;
  }
  if (reply) *reply = submitter.receive(120s);
  return answered;
}

TEST(FaultSubmit, StatusIsAnsweredWhileAMillionCellJobIsWritten) {
  TempDir dir;
  Farm farm(dir);
  farm.start_coordinator();
  FakeWorker submitter(farm.endpoint);
  proto::Envelope reply;
  const int answered = status_replies_while_submitting(farm, submitter, million_cell_job(), 1000000, &reply);
  ASSERT_TRUE(reply.has_submit_reply()) << reply.ShortDebugString();
  EXPECT_GE(answered, 3);
  EXPECT_EQ(reply.submit_reply().n_cells(), 1000000u);
  const proto::StatusReply st = farm.status();
  ASSERT_EQ(st.jobs_size(), 1);
  EXPECT_EQ(st.jobs(0).n_cells(), 1000000u);
  EXPECT_EQ(st.jobs(0).pending(), 1000000u);
  const Db db(farm.db);
  EXPECT_EQ(db.scalar("SELECT count(*) FROM cells"), 1000000);
  EXPECT_EQ(db.scalar("SELECT n_cells FROM jobs"), 1000000);
  // The batches enumerate the grid exactly as the scenario numbers its cells.
  trajlut::Scenario scenario = trajlut::load_scenario(source_dir() + "/examples/catch.yaml");
  for (std::size_t i = 0; i < scenario.axes.size(); ++i) {
    scenario.axes[i].n = i < 3 ? 100 : 1;
    if (i >= 3) scenario.axes[i].hi = scenario.axes[i].lo;
  }
  for (const std::int64_t cell : {std::int64_t{0}, std::int64_t{123457}, std::int64_t{999999}}) {
    EXPECT_EQ(parse_json_numbers(db.text("SELECT params FROM cells WHERE cell_id=" + std::to_string(cell))),
              scenario.cell_params(cell))
        << "cell " << cell;
  }
  expect_intact(farm.db);
}

TEST(FaultSubmit, ACoordinatorKilledWhileWritingAJobLeavesNoPartOfIt) {
  TempDir dir;
  Farm farm(dir);
  farm.start_coordinator();
  FakeWorker submitter(farm.endpoint);
  // A few status rounds into the writing, then kill -9.
  const int answered = status_replies_while_submitting(farm, submitter, million_cell_job(), 3, nullptr);
  ASSERT_EQ(answered, 3) << "the job was written before the coordinator could be killed";
  farm.coordinator->signal(SIGKILL);
  ASSERT_NE(farm.coordinator->wait_for(10s), -1);
  {
    const Db db(farm.db);
    EXPECT_EQ(db.scalar("SELECT n_cells FROM jobs"), 0);  // the mark of an unfinished job
  }
  farm.start_coordinator();
  EXPECT_EQ(farm.status().jobs_size(), 0);
  const Db db(farm.db);
  EXPECT_EQ(db.scalar("SELECT count(*) FROM jobs"), 0);
  EXPECT_EQ(db.scalar("SELECT count(*) FROM cells"), 0);
  EXPECT_EQ(db.scalar("SELECT count(*) FROM axes"), 0);
  expect_intact(farm.db);
  // A small job afterwards is job 1 with all its cells.
  const proto::SubmitReply sub = farm.client().submit(small_catch_job());
  EXPECT_EQ(sub.n_cells(), 8u);
  EXPECT_EQ(db.scalar("SELECT count(*) FROM cells WHERE job_id=" + std::to_string(sub.job_id())), 8);
}

// ---- admission: a flood of silent peers fails no cell -----------------------------------

TEST(FaultAdmission, RoundsOfSilentPeersFailNoCellOnceTheLossBudgetIsSpent) {
  TempDir dir;
  Farm farm(dir);
  farm.start_coordinator({"--max-worker-losses", "3", "--unproven-loss-budget", "16"});
  const proto::SubmitReply sub = farm.client().submit(small_catch_job());
  // Three rounds of 8 peers, each READY + REQUEST 1 and then silent: each round takes all
  // 8 cells and is lost.  Without the budget the third round would fail every cell.
  for (int round = 0; round < 3; ++round) {
    SCOPED_TRACE("round " + std::to_string(round));
    std::vector<std::unique_ptr<FakeWorker>> peers;
    for (int i = 0; i < 8; ++i) {
      peers.push_back(std::make_unique<FakeWorker>(farm.endpoint));
      peers.back()->ready("silent-" + std::to_string(round) + "-" + std::to_string(i));
      peers.back()->request(1);
    }
    ASSERT_TRUE(wait_until([&] { return only_job(farm.status(sub.job_id())).leased() == 8; }, 20s));
    // Silent: lost after the liveness, every cell pending again.
    ASSERT_TRUE(wait_until([&] { return only_job(farm.status(sub.job_id())).pending() == 8; }, 20s));
  }
  const proto::StatusReply st = farm.status(sub.job_id());
  EXPECT_EQ(only_job(st).failed(), 0u);
  EXPECT_EQ(st.counters().cells_abandoned(), 0u);
  EXPECT_EQ(st.counters().worker_losses(), 24u);
  {
    const Db db(farm.db);
    // The first 16 peers were charged (two rounds: one loss per cell each), the rest not.
    EXPECT_EQ(db.scalar("SELECT sum(losses) FROM cells"), 16);
    EXPECT_EQ(db.scalar("SELECT count(*) FROM cells WHERE state='failed'"), 0);
  }
  farm.start_worker("w1");
  ASSERT_TRUE(wait_until([&] { return only_job(farm.status(sub.job_id())).state() == "done"; }, 120s));
  const Db db(farm.db);
  EXPECT_EQ(db.scalar("SELECT count(*) FROM cells WHERE state='done'"), 8);
  expect_intact(farm.db);
}

}  // namespace
}  // namespace trajlut::farm_test
