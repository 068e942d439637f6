#!/bin/sh
# Installs hullcast's build and run dependencies from Debian's packages.
# Idempotent: installs only what is missing, runs apt-get update only then.
set -e
PKGS="build-essential pkg-config
pocl-opencl-icd ocl-icd-opencl-dev opencl-headers clinfo
libopencv-core-dev libopencv-imgproc-dev libopencv-imgcodecs-dev
libopencv-videoio-dev libopencv-video-dev
libembree-dev libcmocka-dev libzmq3-dev libzstd-dev libdeflate-dev libgpiod-dev
libcamera-dev libv4l-dev"
missing=""
for p in $PKGS; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" ||
    missing="$missing $p"
done
if [ -z "$missing" ]; then
  echo "deps: all $(echo $PKGS | wc -w) packages present"
  exit 0
fi
SUDO=""
[ "$(id -u)" -ne 0 ] && SUDO="sudo"
echo "deps: installing:$missing"
$SUDO apt-get update
# shellcheck disable=SC2086
DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y --no-install-recommends $missing
