#!/usr/bin/env bash
# Installs what Trafficscope needs to build and run: system packages (Debian/Ubuntu) and a
# Rust toolchain check. Safe to run again: it installs only what is missing.
set -euo pipefail

PKGS=(clang pkg-config libopencv-core-dev libopencv-imgproc-dev libopencv-imgcodecs-dev
      libopencv-videoio-dev libopencv-video-dev libopencv-dnn-dev mesa-vulkan-drivers xvfb)

missing=()
if command -v dpkg-query >/dev/null 2>&1; then
  for p in "${PKGS[@]}"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
  done
  if [ ${#missing[@]} -gt 0 ]; then
    echo "setup: installing system packages: ${missing[*]}" >&2
    SUDO=""
    if [ "$(id -u)" -ne 0 ]; then
      command -v sudo >/dev/null 2>&1 || { echo "setup: need root or sudo to install: ${missing[*]}" >&2; exit 1; }
      SUDO="sudo"
    fi
    $SUDO apt-get update -qq
    DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
  fi
else
  cat >&2 <<MSG
setup: this is not a Debian/Ubuntu system, so nothing was installed automatically.
Install these yourself (names vary by distribution): clang, pkg-config, OpenCV 4 development
files (core, imgproc, imgcodecs, videoio with FFmpeg, video, dnn), Mesa's Vulkan drivers, Xvfb.
Then set OPENCV_LINK_PATHS and OPENCV_INCLUDE_PATHS in .cargo/config.toml to match your system.
MSG
fi

if ! command -v cargo >/dev/null 2>&1; then
  echo "setup: cargo not found; install Rust (https://rustup.rs) and run this again" >&2
  exit 1
fi
