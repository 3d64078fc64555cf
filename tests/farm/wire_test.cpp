// Protocol pieces without daemons: CellResult round trip through the wire,
// result validation, envelope decoding, loopback classification, key files.
#include <gtest/gtest.h>

#include <fstream>

#include "farm_harness.h"
#include "trajlut/coordinator/coordinator.h"
#include "trajlut/proto/convert.h"
#include "trajlut/proto/curve_keys.h"
#include "trajlut/proto/wire.h"

namespace trajlut::farm_test {
namespace {

CellResult sample_result() {
  CellResult r;
  r.status = CellStatus::kInfeasible;
  r.reason = "NLOPT_FTOL_REACHED; worst: terminal velocity z";
  r.cost = 258.75366621481201;
  r.max_violation = 0.068448676809319603;
  r.T = 0.48780710934949502;
  r.n_joints = 2;
  r.n_ctrl = 3;
  r.coefficients = {0.1, -0.2, 0.3, 1e-300, -1e300, 0.6};
  r.n_via = 2;
  r.t_via = {0, 0.4878};
  r.q_via = {1, 2, 3, 4};
  r.base_pose_via = {0, 0, 0, 1, 0, 0, 0, 1, 2, 3, 0.5, 0.5, 0.5, 0.5};
  r.min_signed_distance = -0.0125;
  r.iterations = 41;
  r.evaluations = 146;
  r.starts = 4;
  r.best_start = 2;
  r.time = {1.25, 0.5, 0.125, 0.25, 0.375};
  return r;
}

TEST(FarmWire, CellResultRoundTripsEveryField) {
  const CellResult in = sample_result();
  proto::Envelope env;
  proto::to_proto(in, env.mutable_result()->mutable_result());
  const std::string bytes = proto::encode(env);
  const proto::Decoded d = proto::decode(bytes.data(), bytes.size(), proto::kDefaultMaxMessageBytes);
  ASSERT_EQ(d.status, proto::DecodeStatus::kOk) << d.reason;
  EXPECT_EQ(proto::validate(d.envelope.result().result()), "");
  const CellResult out = proto::from_proto(d.envelope.result().result());
  // Exact: protobuf carries IEEE doubles bit for bit.
  EXPECT_EQ(out.status, in.status);
  EXPECT_EQ(out.reason, in.reason);
  EXPECT_EQ(out.cost, in.cost);
  EXPECT_EQ(out.max_violation, in.max_violation);
  EXPECT_EQ(out.T, in.T);
  EXPECT_EQ(out.n_joints, in.n_joints);
  EXPECT_EQ(out.n_ctrl, in.n_ctrl);
  EXPECT_EQ(out.coefficients, in.coefficients);
  EXPECT_EQ(out.n_via, in.n_via);
  EXPECT_EQ(out.t_via, in.t_via);
  EXPECT_EQ(out.q_via, in.q_via);
  EXPECT_EQ(out.base_pose_via, in.base_pose_via);
  EXPECT_EQ(out.min_signed_distance, in.min_signed_distance);
  EXPECT_EQ(out.iterations, in.iterations);
  EXPECT_EQ(out.evaluations, in.evaluations);
  EXPECT_EQ(out.starts, in.starts);
  EXPECT_EQ(out.best_start, in.best_start);
  EXPECT_EQ(out.time.wall_s, in.time.wall_s);
  EXPECT_EQ(out.time.collision_s, in.time.collision_s);
  EXPECT_EQ(out.time.gpu_wait_s, in.time.gpu_wait_s);
  EXPECT_EQ(out.time.dynamics_s, in.time.dynamics_s);
  EXPECT_EQ(out.time.solver_s, in.time.solver_s);
}

TEST(FarmWire, ValidateNamesTheInconsistentField) {
  proto::CellResult r;
  proto::to_proto(sample_result(), &r);
  r.mutable_q_via()->RemoveLast();
  EXPECT_NE(proto::validate(r).find("q_via"), std::string::npos);
  proto::to_proto(sample_result(), &r);
  r.mutable_base_pose_via()->RemoveLast();
  EXPECT_NE(proto::validate(r).find("base_pose_via"), std::string::npos);
  proto::to_proto(sample_result(), &r);
  r.set_coefficients(0, std::numeric_limits<double>::quiet_NaN());
  EXPECT_NE(proto::validate(r).find("non-finite"), std::string::npos);
  proto::to_proto(sample_result(), &r);
  r.set_n_via(-1);
  EXPECT_NE(proto::validate(r), "");
}

TEST(FarmWire, DecodeClassifiesBadInput) {
  proto::Envelope hb;
  hb.mutable_heartbeat();
  const std::string ok = proto::encode(hb);
  EXPECT_EQ(proto::decode(ok.data(), ok.size(), 1024).status, proto::DecodeStatus::kOk);
  EXPECT_EQ(proto::decode(ok.data(), ok.size(), ok.size() - 1).status,
            proto::DecodeStatus::kOversized);
  const std::string garbage = "\xff\xff\xff";
  EXPECT_EQ(proto::decode(garbage.data(), garbage.size(), 1024).status,
            proto::DecodeStatus::kMalformed);
  proto::Envelope empty;
  const std::string no_body = proto::encode(empty);
  EXPECT_EQ(proto::decode(no_body.data(), no_body.size(), 1024).status,
            proto::DecodeStatus::kUnknownCommand);
  hb.set_protocol_version(2);
  std::string v2;
  hb.SerializeToString(&v2);
  const proto::Decoded d = proto::decode(v2.data(), v2.size(), 1024);
  EXPECT_EQ(d.status, proto::DecodeStatus::kVersionMismatch);
  EXPECT_NE(d.reason.find("version 2"), std::string::npos) << d.reason;
}

TEST(FarmWire, LoopbackEndpoints) {
  using coordinator::is_loopback_endpoint;
  EXPECT_TRUE(is_loopback_endpoint("tcp://127.0.0.1:5555"));
  EXPECT_TRUE(is_loopback_endpoint("tcp://127.1.2.3:*"));
  EXPECT_TRUE(is_loopback_endpoint("tcp://localhost:5555"));
  EXPECT_TRUE(is_loopback_endpoint("tcp://[::1]:5555"));
  EXPECT_TRUE(is_loopback_endpoint("ipc:///tmp/trajlut.sock"));
  EXPECT_FALSE(is_loopback_endpoint("tcp://0.0.0.0:5555"));
  EXPECT_FALSE(is_loopback_endpoint("tcp://*:5555"));
  EXPECT_FALSE(is_loopback_endpoint("tcp://10.0.0.7:5555"));
  EXPECT_FALSE(is_loopback_endpoint("tcp://127.0.0.1.example.com:5555"));
  EXPECT_FALSE(is_loopback_endpoint("tcp://eth0:5555"));
  EXPECT_FALSE(is_loopback_endpoint("tcp://[::]:5555"));
}

TEST(FarmWire, CurveKeyFilesRoundTripAndBadFilesAreNamed) {
  TempDir dir;
  const proto::CurveKeyPair keys = proto::generate_curve_keypair();
  proto::write_curve_keypair(keys, dir.file("k"));
  EXPECT_EQ(proto::read_curve_key_file(dir.file("k.key")), keys.secret_z85);
  EXPECT_EQ(proto::read_curve_key_file(dir.file("k.pub")), keys.public_z85);
  EXPECT_EQ(proto::curve_public_from_secret(keys.secret_z85), keys.public_z85);
  std::ofstream(dir.file("bad.pub")) << "not-a-key\n";
  try {
    proto::read_curve_key_file(dir.file("bad.pub"));
    ADD_FAILURE() << "bad key accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("bad.pub"), std::string::npos) << e.what();
  }
  EXPECT_THROW(proto::read_curve_key_file(dir.file("missing.pub")), std::runtime_error);
}

}  // namespace
}  // namespace trajlut::farm_test
