#!/bin/sh
# Makes sure the tests can run: a Vulkan driver (scripts/ensure-driver.sh) and, on Linux, what
# the viewer's window test uses: Xvfb (a display without a screen), ImageMagick (screenshots)
# and xdotool (mouse and keys), and the Python bindings' tests: Python 3 with venv and pip,
# installed from Debian's packages where missing.
set -eu
sh "$(dirname "$0")/ensure-driver.sh"
[ "$(uname -s)" = Linux ] || exit 0
missing=""
command -v xvfb-run >/dev/null 2>&1 || missing="$missing xvfb xauth"
command -v import >/dev/null 2>&1 && command -v convert >/dev/null 2>&1 || missing="$missing imagemagick"
command -v xdotool >/dev/null 2>&1 || missing="$missing xdotool"
python3 -c "import venv, ensurepip" >/dev/null 2>&1 || missing="$missing python3 python3-venv python3-pip"
[ -n "$missing" ] || exit 0
echo "ensure-test-tools: installing$missing" >&2
if [ "$(id -u)" = 0 ]; then sudo=""; else sudo="sudo"; fi
$sudo apt-get update -qq
DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq $missing >/dev/null
