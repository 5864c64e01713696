// multiscope keys: a CURVE key pair for a node or a client (Z85 text).
#include <cstdio>
#include <iostream>
#include <nlohmann/json.hpp>

#include "commands.h"
#include "multiscope/net/curve_keys.h"

namespace multiscope::cli {

namespace {
struct KeysArgs {
  std::string out, name = "multiscope";
  bool json = false;
};

void run_keys(const KeysArgs& a) {
  const net::KeyPair k = net::make_key_pair();
  nlohmann::json j = {{"public_key", k.public_z85}, {"curve_available", net::curve_available()}};
  if (a.out.empty()) {
    j["secret_key"] = k.secret_z85;
    if (a.json) {
      std::cout << j.dump() << "\n";
      return;
    }
    std::printf("public = %s\nsecret = %s\n", k.public_z85.c_str(), k.secret_z85.c_str());
    return;
  }
  const net::KeyFiles files = net::save_key_files(k, a.out, a.name);
  j["secret_key_file"] = files.secret_file;
  j["public_key_file"] = files.public_file;
  if (a.json) {
    std::cout << j.dump() << "\n";
    return;
  }
  std::printf("public key %s\n  pair (keep secret) %s\n  public %s\n", k.public_z85.c_str(), files.secret_file.c_str(),
              files.public_file.c_str());
}
}  // namespace

void add_keys_command(CLI::App& app) {
  auto a = std::make_shared<KeysArgs>();
  CLI::App* c =
      app.add_subcommand("keys", "Make a CURVE key pair for a node or a client (list the public key in the rig)");
  c->add_option("--out", a->out, "Folder for NAME.key (the pair, mode 0600) and NAME.pub; without it, print the pair");
  c->add_option("--name", a->name, "File name stem (default multiscope)");
  c->add_flag("--json", a->json, "JSON output");
  c->callback([a] { run_keys(*a); });
}

}  // namespace multiscope::cli
