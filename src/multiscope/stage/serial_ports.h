#pragma once
// Serial lines through libserialport: listing the ports (`multiscope
// devices`) and opening one at 8N1 without flow control. libserialport looks
// a port up in sysfs before it opens it, and a pseudo-terminal has no entry
// there; such a port (an emulator's pty) is opened with termios instead.
// Either way the result is a non-blocking file descriptor that the port
// reads and writes with the same code.
#include <memory>
#include <string>
#include <vector>

struct sp_port;

namespace multiscope::stage {

class SerialHandle {
 public:
  // RuntimeFailure naming the port and the reason when it cannot be opened.
  static std::unique_ptr<SerialHandle> open(const std::string& path, int baud);
  ~SerialHandle();
  SerialHandle(const SerialHandle&) = delete;
  SerialHandle& operator=(const SerialHandle&) = delete;
  int fd() const { return fd_; }
  bool through_libserialport() const { return port_ != nullptr; }

 private:
  SerialHandle() = default;
  sp_port* port_ = nullptr;
  int fd_ = -1;
};

struct SerialPortInfo {
  std::string name;         // /dev/ttyUSB0
  std::string description;  // libserialport's
  std::string transport;    // native, usb, bluetooth
  int usb_vid = -1, usb_pid = -1;
  std::string manufacturer, product, serial_number;
};

// RuntimeFailure when the system cannot be asked.
std::vector<SerialPortInfo> list_serial_ports();

}  // namespace multiscope::stage
