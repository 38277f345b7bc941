#!/usr/bin/env bash
# Makes the --web.console.libraries directory of undertow's consoles: DIR with
# Debian's prom.lib (package prometheus ships it as an example, found with
# dpkg -L) and console_libraries/undertow.lib, as symlinks. Prints DIR.
#   console_libraries.sh DIR
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
dir="$1"
prom_lib="$(dpkg -L prometheus 2>/dev/null | grep '/console_libraries/prom\.lib$' | head -1 || true)"
if [ -z "$prom_lib" ] || [ ! -f "$prom_lib" ]; then
  echo "console_libraries.sh: Debian's prom.lib not found (dpkg -L prometheus; run scripts/deps)" >&2
  exit 1
fi
mkdir -p "$dir"
ln -sfn "$prom_lib" "$dir/prom.lib"
ln -sfn "$here/console_libraries/undertow.lib" "$dir/undertow.lib"
echo "$dir"
