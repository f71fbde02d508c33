#!/bin/sh
# Generate a MAVLink 2 signing key: 32 random bytes as 64 hex digits in a file of mode 0600.
#
#   deploy/mavlink-signing-key.sh /etc/mavp/mavlink.key
#
# The same key goes to three places (docs/deploy.md, "Provision keys"):
#   1. the autopilot: ArduPilot stores the key it receives in a SETUP_SIGNING message. With MAVProxy
#      connected over USB (ArduPilot accepts unsigned messages on USB, so you cannot lock yourself out):
#          mavproxy.py --master /dev/ttyACM0
#          module load signing
#          signing setup <64-hex-digit key>
#      (https://ardupilot.org/mavproxy/docs/modules/signing.html; Mission Planner: Config > Planner >
#      "Mavlink Signing".) Once set, ArduPilot refuses unsigned commands on every non-USB link.
#   2. the onboard process: link_signing_key_hex: <key> in /etc/mavp/onboard.yaml
#   3. the simulator, to rehearse: mavp bridge --signing-key-file FILE (or signing_key_hex: in its config)
#
# The key is a secret: it never goes into git, a log or a chat; anyone holding it can command the vehicle.
# Signing authenticates messages, it does not encrypt them.
set -eu

out="${1:-}"
if [ -z "$out" ] || [ "$out" = "-h" ] || [ "$out" = "--help" ]; then
    sed -n '2,20p' "$0" | sed 's/^# \{0,1\}//'
    exit 2
fi
if [ -e "$out" ]; then
    echo "error: $out exists; not overwriting a key (remove it first if you mean to rotate keys)" >&2
    exit 1
fi
dir=$(dirname "$out")
mkdir -p "$dir"
umask 077
if command -v od >/dev/null 2>&1; then
    key=$(od -An -N32 -tx1 /dev/urandom | tr -d ' \n')
else
    key=$(python3 -c 'import secrets; print(secrets.token_hex(32))')
fi
if [ "${#key}" -ne 64 ]; then
    echo "error: could not read 32 random bytes" >&2
    exit 1
fi
printf '%s\n' "$key" > "$out"
chmod 600 "$out"
echo "wrote $out (mode 600)"
echo "key: $key"
echo "autopilot (MAVProxy over USB):  module load signing; signing setup $key"
echo "onboard config:                 link_signing_key_hex: $key"
echo "simulator:                      mavp bridge --signing-key-file $out"
