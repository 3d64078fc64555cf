#include "keygen_command.h"

#include <filesystem>
#include <iostream>
#include <memory>
#include <string>

#include "exit_codes.h"
#include "trajlut/proto/curve_keys.h"

namespace trajlut::cli {
namespace {

namespace fs = std::filesystem;

struct KeygenOptions {
  std::string out_dir = ".";
  std::string name;
  bool force = false;
};

void run_keygen(const KeygenOptions& options) {
  const fs::path dir(options.out_dir);
  const fs::path prefix = dir / options.name;
  const fs::path secret_path = fs::path(prefix.string() + ".key");
  const fs::path public_path = fs::path(prefix.string() + ".pub");
  // Overwriting a deployed secret key would lock out every peer that trusts it.
  for (const fs::path& path : {secret_path, public_path}) {
    if (!options.force && fs::exists(path)) {
      throw CliError(Exit::kUsage, path.string() + " already exists (pass --force to overwrite)");
    }
  }
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw CliError(Exit::kRuntime, "cannot create " + dir.string() + ": " + ec.message());

  // zmq_curve_keypair, written as one Z85 key per file (proto/curve_keys.h).
  const proto::CurveKeyPair keys = proto::generate_curve_keypair();
  proto::write_curve_keypair(keys, prefix.string());
  std::cout << "secret key: " << secret_path.string() << " (mode 0600, keep it on this host)\n"
            << "public key: " << public_path.string() << " " << keys.public_z85 << '\n';
}

}  // namespace

void add_keygen_command(CLI::App& app) {
  auto options = std::make_shared<KeygenOptions>();
  CLI::App* sub =
      app.add_subcommand("keygen", "Generate a CURVE key pair for the coordinator or a worker");
  sub->add_option("name", options->name, "Key name, e.g. coordinator or node07")->required();
  sub->add_option("--out-dir,-o", options->out_dir, "Directory for NAME.key and NAME.pub")
      ->capture_default_str();
  sub->add_flag("--force", options->force, "Overwrite existing key files");
  sub->footer(
      "Writes NAME.key (Z85 secret key, mode 0600) and NAME.pub (Z85 public key).\n"
      "The coordinator needs its own .key and an allow-list holding the .pub of every\n"
      "admitted worker (one key per line); each worker needs its own .key and the\n"
      "coordinator's .pub.\n\n"
      "Examples:\n"
      "  trajlut keygen coordinator --out-dir /etc/trajlut/keys\n"
      "  trajlut keygen node07 --out-dir /etc/trajlut/keys\n"
      "  deploy/gen-curve-keys.sh /etc/trajlut/keys node01 node02   # a whole cluster\n");
  sub->callback([options] { run_keygen(*options); });
}

}  // namespace trajlut::cli
