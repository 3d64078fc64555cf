#include "trajlut/coordinator/client.h"

#include <zmq.hpp>

#include "trajlut/common/scenario.h"
#include "trajlut/proto/convert.h"
#include "trajlut/proto/curve_keys.h"
#include "trajlut/proto/wire.h"

namespace trajlut::coordinator {

struct ControlClient::Impl {
  ClientConfig config;
  zmq::context_t ctx{1};
  zmq::socket_t socket;

  explicit Impl(const ClientConfig& c) : config(c) {
    if (config.curve_server_key_file.empty() != config.curve_secret_key_file.empty()) {
      throw std::runtime_error(
          "control client: CURVE needs both the coordinator's public key file and this "
          "client's secret key file");
    }
    connect();
  }

  void connect() {
    socket = zmq::socket_t(ctx, zmq::socket_type::dealer);
    socket.set(zmq::sockopt::linger, 0);
    if (!config.curve_server_key_file.empty()) {
      const std::string secret = proto::read_curve_key_file(config.curve_secret_key_file);
      socket.set(zmq::sockopt::curve_serverkey, proto::read_curve_key_file(config.curve_server_key_file));
      socket.set(zmq::sockopt::curve_secretkey, secret);
      socket.set(zmq::sockopt::curve_publickey, proto::curve_public_from_secret(secret));
    }
    if (config.endpoint.find("tcp://[") == 0) socket.set(zmq::sockopt::ipv6, true);
    socket.connect(config.endpoint);
  }

  proto::Envelope call(proto::Envelope& request, proto::Envelope::BodyCase expected) {
    const std::string bytes = proto::encode(request);
    socket.send(zmq::buffer(bytes), zmq::send_flags::none);
    zmq::pollitem_t item{socket.handle(), 0, ZMQ_POLLIN, 0};
    zmq::poll(&item, 1, config.timeout);
    if (!(item.revents & ZMQ_POLLIN)) {
      // A late reply must not be taken for the next request's: start afresh.
      connect();
      throw ClientError(proto::ERROR_UNSPECIFIED,
                        "no reply from the coordinator at " + config.endpoint + " within " +
                            std::to_string(config.timeout.count()) + " ms");
    }
    zmq::message_t reply;
    if (!socket.recv(reply)) throw ClientError(proto::ERROR_UNSPECIFIED, "receive failed");
    proto::Decoded d = proto::decode(reply.data(), reply.size(), proto::kDefaultMaxMessageBytes * 4);
    if (d.status != proto::DecodeStatus::kOk) {
      throw ClientError(proto::error_code_for(d.status), "bad reply from coordinator: " + d.reason);
    }
    if (d.envelope.has_error()) {
      throw ClientError(d.envelope.error().code(), d.envelope.error().reason());
    }
    if (d.envelope.body_case() != expected) {
      throw ClientError(proto::ERROR_UNKNOWN_COMMAND, "unexpected reply from coordinator");
    }
    return std::move(d.envelope);
  }
};

ControlClient::ControlClient(const ClientConfig& config) : impl_(std::make_unique<Impl>(config)) {}
ControlClient::~ControlClient() = default;

proto::SubmitReply ControlClient::submit(const proto::JobSpec& spec) {
  proto::Envelope env;
  *env.mutable_submit()->mutable_spec() = spec;
  return impl_->call(env, proto::Envelope::kSubmitReply).submit_reply();
}

proto::StatusReply ControlClient::status(std::uint64_t job_id) {
  proto::Envelope env;
  env.mutable_status_request()->set_job_id(job_id);
  return impl_->call(env, proto::Envelope::kStatusReply).status_reply();
}

proto::CancelReply ControlClient::cancel(std::uint64_t job_id) {
  proto::Envelope env;
  env.mutable_cancel()->set_job_id(job_id);
  return impl_->call(env, proto::Envelope::kCancelReply).cancel_reply();
}

proto::JobSpec make_job_spec(const std::string& scenario_path, const std::vector<int>& grid_points,
                             bool resume_existing, const std::string& name) {
  const trajlut::ScenarioSource source = trajlut::read_scenario_source(scenario_path);
  proto::JobSpec spec;
  proto::to_proto(source, spec.mutable_scenario());
  for (const int n : grid_points) spec.mutable_grid()->add_points(n);
  spec.set_resume_existing(resume_existing);
  spec.set_name(name);
  return spec;
}

}  // namespace trajlut::coordinator
