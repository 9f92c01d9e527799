#!/usr/bin/env bash
# Emulated Ethernet for `parallax bench net` and `parallax distributed` (docs/network-results.md).
#
#   scripts/netem.sh up [RATE_MBIT] [HOSTS]   build HOSTS (default 3) namespaces plx-h1..plx-hN,
#                                             each joined by a veth pair to a bridge in plx-sw,
#                                             shaped to RATE_MBIT (default 100) both ways
#   scripts/netem.sh rate RATE_MBIT           re-shape every link
#   scripts/netem.sh status                   addresses and qdisc counters (drops, overlimits)
#   scripts/netem.sh down                     remove everything
#
# Host i is 198.18.0.i/24 (RFC 2544 benchmarking range; nothing else is touched). Run a
# command on host i with `ip netns exec plx-hi CMD`. Shaping is a token bucket (tbf) on both
# egresses of each link (the kernel here has no netem/fq/cake, so no delay, loss or jitter);
# TSO/GSO/GRO are off so that packets are Ethernet-sized; `overhead 24 mpu 84` charges each
# frame its preamble, FCS and inter-frame gap as real Ethernet does. Needs root.
set -euo pipefail

SW=plx-sw
PREFIX=198.18.0
STATE=/run/parallax-netem.hosts

ns_host() { echo "plx-h$1"; }

shape() { # NS DEV RATE_MBIT
    local ns=$1 dev=$2 rate=$3
    ip netns exec "$ns" tc qdisc replace dev "$dev" root tbf rate "${rate}mbit" \
        burst 3028 limit 1514000 overhead 24 mpu 84
}

offloads_off() { # NS DEV
    if command -v ethtool >/dev/null; then
        ip netns exec "$1" ethtool -K "$2" tso off gso off gro off >/dev/null 2>&1 || true
    else
        echo "netem.sh: ethtool not found: GSO/GRO stay on (tbf segments large packets itself)" >&2
    fi
}

hosts() { cat "$STATE" 2>/dev/null || echo 0; }

up() {
    local rate=${1:-100} n=${2:-3}
    if ip netns list | grep -q "^$SW\b"; then
        echo "netem.sh: already up (run '$0 down' first)" >&2
        exit 1
    fi
    ip netns add "$SW"
    ip netns exec "$SW" ip link add br0 type bridge
    ip netns exec "$SW" ip link set br0 up
    ip netns exec "$SW" ip link set lo up
    for i in $(seq 1 "$n"); do
        local h; h=$(ns_host "$i")
        ip netns add "$h"
        ip link add "plx-e$i" type veth peer name "plx-s$i"
        ip link set "plx-e$i" netns "$h"
        ip link set "plx-s$i" netns "$SW"
        ip netns exec "$h" ip link set "plx-e$i" name eth0
        ip netns exec "$h" ip addr add "$PREFIX.$i/24" dev eth0
        ip netns exec "$h" ip link set eth0 up
        ip netns exec "$h" ip link set lo up
        ip netns exec "$SW" ip link set "plx-s$i" master br0
        ip netns exec "$SW" ip link set "plx-s$i" up
        offloads_off "$h" eth0
        offloads_off "$SW" "plx-s$i"
    done
    echo "$n" > "$STATE"
    set_rate "$rate"
    echo "netem.sh: $n hosts ($PREFIX.1..$PREFIX.$n) at $rate Mbit/s; e.g. ip netns exec $(ns_host 1) CMD"
}

set_rate() {
    local rate=$1 n; n=$(hosts)
    for i in $(seq 1 "$n"); do
        shape "$(ns_host "$i")" eth0 "$rate"
        shape "$SW" "plx-s$i" "$rate"
    done
}

status() {
    local n; n=$(hosts)
    for i in $(seq 1 "$n"); do
        local h; h=$(ns_host "$i")
        echo "== $h"
        ip netns exec "$h" ip -br addr show dev eth0
        ip netns exec "$h" tc -s qdisc show dev eth0 | sed -n '1,3p'
        echo "-- switch port plx-s$i"
        ip netns exec "$SW" tc -s qdisc show dev "plx-s$i" | sed -n '1,3p'
    done
}

down() {
    local n; n=$(hosts)
    for i in $(seq 1 "$n"); do ip netns del "$(ns_host "$i")" 2>/dev/null || true; done
    ip netns del "$SW" 2>/dev/null || true
    rm -f "$STATE"
}

case "${1:-}" in
    up) up "${2:-100}" "${3:-3}" ;;
    rate) set_rate "${2:?rate in Mbit/s}" ;;
    status) status ;;
    down) down ;;
    *) sed -n '2,16p' "$0"; exit 2 ;;
esac
