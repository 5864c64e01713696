#include "multiscope/stage/serial_ports.h"

#include <fcntl.h>
#include <libserialport.h>
#include <sys/ioctl.h>
#include <termios.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "multiscope/common/error.h"

namespace multiscope::stage {

namespace {

speed_t termios_speed(int baud) {
  switch (baud) {
    case 300:
      return B300;
    case 1200:
      return B1200;
    case 2400:
      return B2400;
    case 4800:
      return B4800;
    case 9600:
      return B9600;
    case 19200:
      return B19200;
    case 38400:
      return B38400;
    case 57600:
      return B57600;
    case 115200:
      return B115200;
    case 230400:
      return B230400;
    case 460800:
      return B460800;
    case 921600:
      return B921600;
    case 1000000:
      return B1000000;
    case 2000000:
      return B2000000;
    case 4000000:
      return B4000000;
    default:
      return 0;
  }
}

std::string sp_error(const std::string& path, const std::string& step) {
  char* m = sp_last_error_message();
  std::string msg = "serial port " + path + ": " + step + ": " + (m ? m : "unknown error");
  if (m) sp_free_error_message(m);
  return msg;
}

// A pseudo-terminal (or any tty libserialport does not know), with termios.
int open_with_termios(const std::string& path, int baud) {
  const speed_t speed = termios_speed(baud);
  if (speed == 0)
    throw RuntimeFailure("serial port " + path + ": " + std::to_string(baud) + " baud is not a standard rate");
  const int fd = ::open(path.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) throw RuntimeFailure("serial port " + path + ": cannot open: " + std::strerror(errno));
  termios t{};
  if (!isatty(fd) || tcgetattr(fd, &t) != 0) {
    const int e = errno;
    ::close(fd);
    throw RuntimeFailure("serial port " + path + ": not a serial line: " + std::strerror(e));
  }
  cfmakeraw(&t);
  t.c_cflag |= CLOCAL | CREAD;
  t.c_cflag &= ~(CSTOPB | PARENB | CRTSCTS);
  t.c_cc[VMIN] = 0;
  t.c_cc[VTIME] = 0;
  cfsetispeed(&t, speed);
  cfsetospeed(&t, speed);
  if (tcsetattr(fd, TCSANOW, &t) != 0) {
    const int e = errno;
    ::close(fd);
    throw RuntimeFailure("serial port " + path + ": cannot configure: " + std::strerror(e));
  }
  return fd;
}

}  // namespace

std::unique_ptr<SerialHandle> SerialHandle::open(const std::string& path, int baud) {
  std::unique_ptr<SerialHandle> h(new SerialHandle);
  sp_port* p = nullptr;
  if (sp_get_port_by_name(path.c_str(), &p) == SP_OK) {
    h->port_ = p;
    if (sp_open(p, SP_MODE_READ_WRITE) != SP_OK) {
      const std::string why = sp_error(path, "cannot open");
      sp_free_port(p);
      h->port_ = nullptr;
      throw RuntimeFailure(why);
    }
    if (sp_set_baudrate(p, baud) != SP_OK || sp_set_bits(p, 8) != SP_OK || sp_set_parity(p, SP_PARITY_NONE) != SP_OK ||
        sp_set_stopbits(p, 1) != SP_OK || sp_set_flowcontrol(p, SP_FLOWCONTROL_NONE) != SP_OK)
      throw RuntimeFailure(sp_error(path, "cannot set " + std::to_string(baud) + " baud, 8N1, no flow control"));
    int fd = -1;
    if (sp_get_port_handle(p, &fd) != SP_OK) throw RuntimeFailure(sp_error(path, "no file descriptor"));
    h->fd_ = fd;
    ::fcntl(fd, F_SETFL, ::fcntl(fd, F_GETFL) | O_NONBLOCK);
  } else {
    h->fd_ = open_with_termios(path, baud);
  }
  // One owner per line: a second process opening it fails (except root's).
  ::ioctl(h->fd_, TIOCEXCL);
  tcflush(h->fd_, TCIOFLUSH);
  return h;
}

SerialHandle::~SerialHandle() {
  if (fd_ >= 0) ::ioctl(fd_, TIOCNXCL);
  if (port_) {
    sp_close(port_);
    sp_free_port(port_);
  } else if (fd_ >= 0) {
    ::close(fd_);
  }
}

std::vector<SerialPortInfo> list_serial_ports() {
  sp_port** list = nullptr;
  if (sp_list_ports(&list) != SP_OK) throw RuntimeFailure(sp_error("(all)", "cannot list the serial ports"));
  std::vector<SerialPortInfo> out;
  for (int i = 0; list[i]; ++i) {
    sp_port* p = list[i];
    SerialPortInfo info;
    auto text = [](const char* s) { return std::string(s ? s : ""); };
    info.name = text(sp_get_port_name(p));
    info.description = text(sp_get_port_description(p));
    switch (sp_get_port_transport(p)) {
      case SP_TRANSPORT_USB: {
        info.transport = "usb";
        int vid = -1, pid = -1;
        if (sp_get_port_usb_vid_pid(p, &vid, &pid) == SP_OK) info.usb_vid = vid, info.usb_pid = pid;
        info.manufacturer = text(sp_get_port_usb_manufacturer(p));
        info.product = text(sp_get_port_usb_product(p));
        info.serial_number = text(sp_get_port_usb_serial(p));
        break;
      }
      case SP_TRANSPORT_BLUETOOTH:
        info.transport = "bluetooth";
        break;
      default:
        info.transport = "native";
    }
    out.push_back(info);
  }
  sp_free_port_list(list);
  return out;
}

}  // namespace multiscope::stage
