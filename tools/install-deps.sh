#!/usr/bin/env bash
# Installs what armctl needs and is missing; idempotent (a second run installs nothing).
#   Debian packages: the build, the plant, LCM and its tools, CAN tools, test tools.
#   .venv: Python tools (lcm, numpy, python-can, msgpack), pinocchio (PyPI pin: the model's
#          reference in tests and bench), matplotlib (modelcheck's plots).
set -euo pipefail
cd "$(dirname "$0")/.."

DEBS=(build-essential pkg-config libeigen3-dev libbullet-dev libcmocka-dev liblcm-dev liblcm-bin
      liblcm-java libjchart2d-java libglib2.0-dev liburdfdom-dev libcyaml-dev libyaml-dev libmsgpack-dev can-utils
      default-jdk-headless python3-venv iproute2 util-linux rt-tests
      qemu-system-x86 busybox-static cpio liborocos-kdl-dev)
PY=(lcm numpy python-can msgpack pin==4.1.0 matplotlib)

sudo_cmd=()
if [ "$(id -u)" -ne 0 ]; then sudo_cmd=(sudo); fi

missing=()
for p in "${DEBS[@]}"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q 'install ok installed' || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
    echo "deps: installing Debian packages: ${missing[*]}"
    export DEBIAN_FRONTEND=noninteractive
    "${sudo_cmd[@]}" apt-get update -qq
    "${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi

if [ ! -x .venv/bin/python ]; then
    echo "deps: creating .venv"
    python3 -m venv .venv
fi
if ! .venv/bin/python -c 'import lcm, numpy, can, msgpack, pinocchio, matplotlib' 2>/dev/null; then
    echo "deps: installing Python packages into .venv: ${PY[*]}"
    .venv/bin/pip install -q --disable-pip-version-check "${PY[@]}"
fi
.venv/bin/python -c 'import lcm, numpy, can, msgpack, pinocchio, matplotlib' || { echo "deps: .venv is missing a package" >&2; exit 1; }
