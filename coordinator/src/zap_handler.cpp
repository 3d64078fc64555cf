#include "zap_handler.h"

#include <spdlog/spdlog.h>

#include <array>
#include <chrono>
#include <vector>
#include <zmq_addon.hpp>

#include "trajlut/daemon/poll.h"
#include "trajlut/proto/curve_keys.h"

namespace trajlut::coordinator {

namespace {

// The ZAP handler's inproc endpoint is fixed by RFC 27.
constexpr const char* kZapEndpoint = "inproc://zeromq.zap.01";

}  // namespace

ZapHandler::ZapHandler(zmq::context_t& ctx, const std::string& allow_list_file)
    : socket_(ctx, zmq::socket_type::rep) {
  for (const std::string& z85 : proto::read_curve_allow_list(allow_list_file)) {
    std::array<std::uint8_t, 32> key{};
    zmq_z85_decode(key.data(), z85.c_str());
    allowed_keys_.emplace(reinterpret_cast<const char*>(key.data()), key.size());
  }
  socket_.set(zmq::sockopt::linger, 0);
  socket_.bind(kZapEndpoint);
  thread_ = std::thread([this] { loop(); });
}

ZapHandler::~ZapHandler() {
  request_stop();
  if (thread_.joinable()) thread_.join();
}

void ZapHandler::loop() {
  while (!stop_.load()) {
    std::vector<zmq::message_t> req;
    zmq::pollitem_t item{socket_.handle(), 0, ZMQ_POLLIN, 0};
    // Bounded wait so a stop request is seen.
    daemon::poll_eintr_safe(&item, 1, std::chrono::milliseconds(100));
    if (!(item.revents & ZMQ_POLLIN)) continue;
    if (!zmq::recv_multipart(socket_, std::back_inserter(req))) continue;
    // RFC 27: version, request id, domain, address, routing id, mechanism, credentials...
    const std::string request_id = req.size() > 1 ? req[1].to_string() : "";
    const std::string mechanism = req.size() > 5 ? req[5].to_string() : "";
    const std::string address = req.size() > 3 ? req[3].to_string() : "?";
    bool ok = false;
    std::string text = "client key not on the allow-list";
    if (mechanism != "CURVE") {
      text = "mechanism " + mechanism + " refused: CURVE required";
    } else if (req.size() > 6 && allowed_keys_.count(req[6].to_string()) != 0) {
      ok = true;
      text = "OK";
    }
    if (!ok) {
      refused_.fetch_add(1);
      spdlog::warn("CURVE: refused connection from {}: {}", address, text);
    }
    std::array<zmq::const_buffer, 6> reply{
        zmq::str_buffer("1.0"), zmq::buffer(request_id),
        zmq::buffer(std::string_view(ok ? "200" : "400")), zmq::buffer(text),
        zmq::str_buffer(""), zmq::str_buffer("")};
    zmq::send_multipart(socket_, reply);
  }
}

}  // namespace trajlut::coordinator
