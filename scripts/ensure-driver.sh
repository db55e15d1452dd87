#!/bin/sh
# Makes sure a Vulkan driver is present. On a Linux machine without one (a headless box, CI),
# installs Mesa's lavapipe, the CPU Vulkan driver, from Debian's packages. Elsewhere (macOS with
# Metal, Windows with DX12, Linux with a GPU driver) it does nothing.
set -eu
[ "$(uname -s)" = Linux ] || exit 0
for dir in /usr/share/vulkan/icd.d /etc/vulkan/icd.d /usr/local/share/vulkan/icd.d; do
    if ls "$dir"/*.json >/dev/null 2>&1; then
        exit 0
    fi
done
echo "ensure-driver: no Vulkan driver found; installing Mesa's lavapipe (mesa-vulkan-drivers)" >&2
if [ "$(id -u)" = 0 ]; then sudo=""; else sudo="sudo"; fi
$sudo apt-get update -qq
DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq mesa-vulkan-drivers >/dev/null
