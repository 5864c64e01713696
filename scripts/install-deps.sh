#!/usr/bin/env bash
# Installs the Debian packages multiscope needs, only those that are missing.
# Idempotent: with everything present it changes nothing and asks no mirror.
set -euo pipefail

packages=(
  g++ cmake ninja-build make pkg-config python3
  clang-format           # make check-format (CI)
  clang-14 libclang-rt-14-dev  # make fuzz: libFuzzer with ASan and UBSan (the fuzz preset)
  libopencv-dev          # images, I/O, warps, DFT
  libcli11-dev           # command line
  nlohmann-json3-dev     # JSON output and files
  libgtest-dev libgmock-dev  # tests
  libbenchmark-dev       # benchmarks
  libopencv-contrib-dev  # filter: thinning (ximgproc)
  libfftw3-dev           # filter: the notch filter's transforms
  gnuplot-nox            # histogram --plot, experiment plots (PNG)
  libsqlite3-dev         # db: the parts database
  libzmq3-dev cppzmq-dev # net: messaging between nodes
  protobuf-compiler libprotobuf-dev  # net: message definitions
  libcpp-httplib-dev chromium  # web: the web node's HTTP server; the browser of its end-to-end tests
  libserialport-dev      # stage: serial ports of the stage controllers (PI GCS, Zaber)
  libaravis-dev aravis-tools  # camera: GenICam cameras (Aravis 0.8); its fake GigE Vision camera for the tests
  libusb-1.0-0-dev       # camera: aravis-0.8.pc requires it, but libaravis-dev does not pull it in
  libtiff-dev            # record: OME-TIFF recordings
  python3-tifffile       # record: tests read recordings back with a reader we did not write
)

# web: Node.js and npm build the page (Debian's, unless a Node.js is already installed).
command -v npm >/dev/null || packages+=(nodejs npm)

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]} == 0)); then
  exit 0
fi
echo "install-deps: installing ${missing[*]}"
SUDO=""
if [[ $(id -u) -ne 0 ]]; then SUDO="sudo"; fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -q
$SUDO apt-get install -y -q --no-install-recommends "${missing[@]}"
