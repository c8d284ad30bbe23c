#!/usr/bin/env bash
# Sets up .venv at the repository root with the Python agents' one
# dependency, iceoryx2's own Python bindings, pinned to the version of the
# Rust crate (a manylinux wheel from PyPI). Does nothing when it is there
# already. Usage: examples/python/setup_venv.sh   (then: .venv/bin/python)
set -euo pipefail
cd "$(dirname "$0")/../.."
VERSION=0.10.0
if .venv/bin/python -c "import importlib.metadata as m, sys; sys.exit(m.version('iceoryx2') != '$VERSION')" 2>/dev/null; then
  echo "examples/python/setup_venv.sh: .venv has iceoryx2 $VERSION" >&2
  exit 0
fi
if ! python3 -c 'import venv, ensurepip' 2>/dev/null; then
  if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null; then
    echo "examples/python/setup_venv.sh: installing Debian's python3-venv" >&2
    export DEBIAN_FRONTEND=noninteractive
    apt-get update -qq && apt-get install -y python3-venv
  else
    echo "examples/python/setup_venv.sh: python3 cannot make a venv: run  sudo apt-get install -y python3-venv  and then this script again" >&2
    exit 2
  fi
fi
echo "examples/python/setup_venv.sh: creating .venv and installing iceoryx2==$VERSION from PyPI" >&2
python3 -m venv .venv
.venv/bin/python -m pip install --quiet --disable-pip-version-check "iceoryx2==$VERSION"
