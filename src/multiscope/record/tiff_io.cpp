#include "multiscope/record/tiff_io.h"

#include <cstdarg>
#include <cstdio>

namespace multiscope::record {

namespace {

std::string format(const char* module, const char* fmt, va_list ap) {
  char buf[512];
  std::vsnprintf(buf, sizeof buf, fmt, ap);
  return (module && *module ? std::string(module) + ": " : std::string()) + buf;
}

int on_error(TIFF*, void* user, const char* module, const char* fmt, va_list ap) {
  auto* m = static_cast<TiffMessages*>(user);
  if (m->first_error.empty()) m->first_error = format(module, fmt, ap);
  return 1;  // handled: libtiff's process-wide handler is not called
}

int on_warning(TIFF*, void* user, const char* module, const char* fmt, va_list ap) {
  static_cast<TiffMessages*>(user)->last_warning = format(module, fmt, ap);
  return 1;
}

}  // namespace

TiffOptionsPtr tiff_options(TiffMessages* messages) {
  TiffOptionsPtr o(TIFFOpenOptionsAlloc());
  TIFFOpenOptionsSetErrorHandlerExtR(o.get(), on_error, messages);
  TIFFOpenOptionsSetWarningHandlerExtR(o.get(), on_warning, messages);
  return o;
}

}  // namespace multiscope::record
