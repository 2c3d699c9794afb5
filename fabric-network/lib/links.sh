# `network.sh up --hosts --links toxiproxy`: every connection into a host passes a Toxiproxy
# listener (install.sh builds Toxiproxy v2.11.0; the kernel here has no netem), so that the link
# into each host can be given latency, jitter, a bandwidth limit, or be cut:
#   - host i gets a second address on the bridge, $HOSTS_SUBNET.<100+i>, held by the root
#     namespace, where Toxiproxy listens on each of the host's ports and forwards to the host;
#   - every hosts file names host i at that address, except the host's own, which names it at
#     its own address (a host reaches itself directly);
#   - Toxiproxy's API listens on $HOSTS_SUBNET.1:8474 (the bridge, nothing on loopback).
# One connection between two hosts passes one listener (the destination's), both directions:
# a toxic of `latency L` on both streams is a one-way latency L on the link, 2L round trip.
# A cut host: its listeners disabled (connections to it refused and closed) and its interface
# down (its own connections out fail at once: no route).

LINKS_FILE=$NET/links
TOXIPROXY_API=$HOSTS_SUBNET.1:8474

links_proxied() { [ "$(cat "$LINKS_FILE" 2>/dev/null)" = toxiproxy ]; }

host_proxy_address() {
  local a; a=$(host_address "$1")
  echo "$HOSTS_SUBNET.$((${a##*.} + 90))"
}

# Where host $1 is reached from the viewer $2 (a host, or - for the root namespace).
address_for() {
  if links_proxied && [ "$1" != "$2" ]; then host_proxy_address "$1"; else host_address "$1"; fi
}

# The ports a host serves: every listener of its nodes (a joinable org's too, before it joins:
# its listeners are made at up, for its machine).
host_ports() {
  local n
  for n in $(machine_nodes); do
    [ "${HOST[$n]}" = "$1" ] || continue
    node_ports "$n" | sed 's/.*://'
  done
}

toxiproxy_config() {
  local h p first=1
  echo "["
  for h in $(hosts_list); do
    for p in $(host_ports "$h"); do
      [ "$first" = 1 ] || echo ","
      first=0
      printf '  {"name": "%s:%s", "listen": "%s:%s", "upstream": "%s:%s", "enabled": true}' \
        "$h" "$p" "$(host_proxy_address "$h")" "$p" "$(host_address "$h")" "$p"
    done
  done
  echo
  echo "]"
}

links_up() {
  [ -x "$FABRIC_BIN/toxiproxy-server" ] || fail "missing $FABRIC_BIN/toxiproxy-server: run bash fabric-network/install.sh first"
  echo toxiproxy >"$LINKS_FILE"
  local h
  for h in $(hosts_list); do ip addr add "$(host_proxy_address "$h")/24" dev "$HOSTS_BRIDGE"; done
  toxiproxy_config >"$NET/toxiproxy.json"
  nohup "$FABRIC_BIN/toxiproxy-server" -host "${TOXIPROXY_API%:*}" -port "${TOXIPROXY_API##*:}" \
    -config "$NET/toxiproxy.json" >>"$(log_file toxiproxy)" 2>&1 </dev/null &
  echo $! >"$(pid_file toxiproxy)"
  local i
  for i in $(seq 1 100); do
    [ "$(toxiproxy_api GET /proxies 2>/dev/null | grep -o '"listen"' | wc -l)" = "$(grep -c '"listen"' "$NET/toxiproxy.json")" ] && return 0
    sleep 0.1
  done
  node_failed toxiproxy "did not serve its $(grep -c '"listen"' "$NET/toxiproxy.json") listeners within 10 s"
}

links_down() {
  stop_node toxiproxy
}

toxiproxy_api() {
  local method=$1 path=$2 body=${3:-}
  curl -sS --fail-with-body --max-time 5 -X "$method" ${body:+-H 'Content-Type: application/json' -d "$body"} \
    "http://$TOXIPROXY_API$path"
}

# The proxies of the links into host $1 (all: every host's).
link_proxies() {
  local h
  for h in $(if [ "$1" = all ]; then hosts_list; else echo "$1"; fi); do
    host_ports "$h" | sed "s/^/$h:/"
  done
}

# Replaces the toxic $2 (latency, bandwidth) on every proxy of $1 with attributes $3 (JSON), on
# both streams; no attributes: removes it.
set_toxic() {
  local target=$1 type=$2 attributes=${3:-} proxy stream
  for proxy in $(link_proxies "$target"); do
    for stream in upstream downstream; do
      toxiproxy_api DELETE "/proxies/$proxy/toxics/$type-$stream" >/dev/null 2>&1 || true
      [ -z "$attributes" ] || toxiproxy_api POST "/proxies/$proxy/toxics" \
        "{\"name\":\"$type-$stream\",\"type\":\"$type\",\"stream\":\"$stream\",\"attributes\":$attributes}" >/dev/null ||
        fail "Toxiproxy refused $type $attributes on $proxy"
    done
  done
}

set_enabled() {
  local target=$1 enabled=$2 proxy
  for proxy in $(link_proxies "$target"); do
    toxiproxy_api POST "/proxies/$proxy" "{\"enabled\":$enabled}" >/dev/null || fail "Toxiproxy could not set $proxy enabled=$enabled"
  done
}

# network.sh link HOST|all latency MS [JITTER_MS] | bandwidth KB_PER_S | cut | heal | clear
cmd_link() {
  local usage="usage: network.sh link HOST|all latency MS [JITTER_MS] | bandwidth KB_PER_S | cut | heal | clear | show"
  on_hosts && links_proxied || fail "link: the network was not brought up with --hosts --links toxiproxy"
  [ $# -ge 2 ] || fail "$usage"
  local target=$1 what=$2 h
  [ "$target" = all ] || hosts_list | grep -qx "$target" || fail "link: no host '$target': all, or one of $(hosts_list | tr '\n' ' ')"
  shift 2
  case "$what" in
    latency)
      [[ "${1:-}" =~ ^[0-9]+$ ]] && [[ "${2:-0}" =~ ^[0-9]+$ ]] || fail "$usage"
      set_toxic "$target" latency "{\"latency\":$1,\"jitter\":${2:-0}}" ;;
    bandwidth)
      [[ "${1:-}" =~ ^[1-9][0-9]*$ ]] || fail "$usage"
      set_toxic "$target" bandwidth "{\"rate\":$1}" ;;
    clear) set_toxic "$target" latency; set_toxic "$target" bandwidth ;;
    cut)
      set_enabled "$target" false
      for h in $(if [ "$target" = all ]; then hosts_list; else echo "$target"; fi); do ip -n "$h" link set eth0 down; done ;;
    heal)
      for h in $(if [ "$target" = all ]; then hosts_list; else echo "$target"; fi); do ip -n "$h" link set eth0 up; done
      set_enabled "$target" true ;;
    show) toxiproxy_api GET /proxies; echo; return ;;
    *) fail "$usage" ;;
  esac
  echo "link into ${target/#all/every host}: $what${*:+ $*}"
}
