#!/usr/bin/env bash
# Install a Vulkan driver SAPIEN accepts, only when none is found.
# SAPIEN needs a Vulkan device even without rendering; Debian 12's Mesa 22.3 lavapipe is
# refused (no VK_KHR_external_semaphore_fd), Mesa >= 24.3 from bookworm-backports works
# and renders camera images on the CPU (llvmpipe).
# usage: .ci/setup_vulkan.sh PYTHON   (a python that can import sapien)
set -euo pipefail
PY=${1:?usage: setup_vulkan.sh PYTHON}
probe() { "$PY" -c "import sapien.render as r; r.get_device_summary()" >/dev/null 2>&1; }
if probe; then exit 0; fi
echo "setup: SAPIEN finds no Vulkan device; installing mesa-vulkan-drivers from bookworm-backports"
if [ "$(id -u)" != 0 ]; then
  echo "setup: this needs root (apt-get). Run as root, or install mesa-vulkan-drivers >= 24.3 yourself." >&2
  exit 1
fi
. /etc/os-release
if [ "${VERSION_CODENAME:-}" = bookworm ]; then
  src=/etc/apt/sources.list.d/bookworm-backports.sources
  if [ ! -f "$src" ]; then
    printf 'Types: deb\nURIs: http://deb.debian.org/debian\nSuites: bookworm-backports\nComponents: main\nSigned-By: /usr/share/keyrings/debian-archive-keyring.gpg\n' > "$src"
  fi
  apt-get update -qq
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq -t bookworm-backports mesa-vulkan-drivers libvulkan1 >/dev/null
else
  apt-get update -qq
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq mesa-vulkan-drivers libvulkan1 >/dev/null
fi
if ! probe; then
  echo "setup: SAPIEN still finds no Vulkan device after installing Mesa; see 'vulkaninfo --summary'" >&2
  exit 1
fi
echo "setup: Vulkan OK: $("$PY" -c 'import sapien.render as r; print(r.get_device_summary().strip().splitlines()[0])' 2>/dev/null)"
