// multiscope devices: what is attached. Serial ports through libserialport
// (where a PI or Zaber controller shows up); cameras join the same listing
// under "cameras" (each source kind adds its own list to it).
#include <cstdio>
#include <iostream>
#include <nlohmann/json.hpp>

#include "commands.h"
#include "multiscope/stage/serial_ports.h"

namespace multiscope::cli {

namespace {

nlohmann::json serial_ports_json() {
  nlohmann::json out = nlohmann::json::array();
  for (const stage::SerialPortInfo& p : stage::list_serial_ports()) {
    nlohmann::json j = {{"name", p.name}, {"description", p.description}, {"transport", p.transport}};
    if (p.transport == "usb") {
      j["usb_vid"] = p.usb_vid;
      j["usb_pid"] = p.usb_pid;
      j["manufacturer"] = p.manufacturer;
      j["product"] = p.product;
      j["serial_number"] = p.serial_number;
    }
    out.push_back(j);
  }
  return out;
}

// Cameras, one entry each ({"kind", "id", "description"}); no camera
// listing is wired in yet.
nlohmann::json cameras_json() { return nlohmann::json::array(); }

void run_devices(bool json) {
  const nlohmann::json j = {{"serial_ports", serial_ports_json()}, {"cameras", cameras_json()}};
  if (json) {
    std::cout << j.dump() << "\n";
    return;
  }
  std::printf("serial ports (%zu)\n", j["serial_ports"].size());
  for (const auto& p : j["serial_ports"]) {
    std::printf("  %-20s %s", p["name"].get<std::string>().c_str(), p["description"].get<std::string>().c_str());
    if (p.contains("usb_vid"))
      std::printf("  (usb %04x:%04x %s)", p["usb_vid"].get<int>(), p["usb_pid"].get<int>(),
                  p["manufacturer"].get<std::string>().c_str());
    std::printf("\n");
  }
  std::printf("cameras (%zu)\n", j["cameras"].size());
  for (const auto& c : j["cameras"])
    std::printf("  %-20s %s\n", c.value("id", "").c_str(), c.value("description", "").c_str());
}

}  // namespace

void add_devices_command(CLI::App& app) {
  auto json = std::make_shared<bool>(false);
  CLI::App* c = app.add_subcommand("devices", "List what is attached: serial ports (stage controllers) and cameras");
  c->add_flag("--json", *json, "JSON output: {\"serial_ports\": [...], \"cameras\": [...]}");
  c->callback([json] { run_devices(*json); });
}

}  // namespace multiscope::cli
