// Fault injection: what an operator types and what a peer sends never destroys or corrupts
// a table.  Real daemons on loopback, raw DEALER peers for forged traffic; after each case
// the table's rows and PRAGMA integrity_check are checked.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <string>
#include <vector>
#include <zmq.hpp>
#include <zmq_addon.hpp>

#include "farm_harness.h"
#include "trajlut/common/cell_result.h"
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
  proto::Envelope receive(std::chrono::milliseconds timeout = 5000ms) {
    const auto end = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < end) {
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
  void ready(const std::string& name, int slots = 1) {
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

}  // namespace
}  // namespace trajlut::farm_test
