# `network.sh up --hosts`: every host the topology names (`host=` of its nodes) becomes a Linux
# network namespace on one bridge this script makes, so that the nodes reach each other by host
# name across real interfaces, as on several machines. What it creates, and `down` removes:
#   bridge   $HOSTS_BRIDGE with $HOSTS_SUBNET.1/24 (the root namespace's address on it: the
#            tests, the daemon and the DApps reach the hosts from there); nothing routes off it
#   per host a namespace named as the host, a veth pair (skc-h<i> on the bridge, eth0 inside)
#            with $HOSTS_SUBNET.<10+i>/24, no default route; /etc/netns/<host>/hosts. The
#            hosts of orgs that join later (when=joined: fleet2) too, from up on: a machine
#            that exists, named in every hosts file, before its org joins (`org add`)
#   $NET/hosts  the same names for the root namespace, seen through a private mount namespace
#            (in_hosts_view) so the machine's /etc/hosts is never touched; $NET/org-hosts
# Invariant: no node binds or dials an address; every name resolves to one of the addresses
# above (or to a Toxiproxy listener of the same /24, lib/links.sh), never to loopback.
# The default (no --hosts) is untouched: one host, the topology's loopback addresses.

HOSTS_SUBNET=${SKILLCHAIN_HOSTS_SUBNET:-10.77.0}
HOSTS_BRIDGE=skc-br0
HOSTS_FILE=$NET/hosts

# The machines of this network, once each: its nodes' hosts and those of the orgs that may
# join it (machine_nodes).
hosts_list() {
  # shellcheck disable=SC2046  # one node a word
  hosts_of $(machine_nodes)
}

# Every host of the topology, whatever the consensus: what down must remove.
all_topology_hosts() {
  local n
  for n in "${NODES[@]}"; do [ -z "${NET_HOST[$n]:-}" ] || echo "${NET_HOST[$n]}"; done | awk '!seen[$0]++'
}

host_address() {
  local i=0 h
  for h in $(all_topology_hosts); do
    i=$((i + 1))
    [ "$h" = "$1" ] && { echo "$HOSTS_SUBNET.$((10 + i))"; return; }
  done
  fail "no host '$1' in $TOPOLOGY"
}
host_veth() {
  local i=0 h
  for h in $(all_topology_hosts); do
    i=$((i + 1))
    [ "$h" = "$1" ] && { echo "skc-h$i"; return; }
  done
}

# Where a node at host name $1 really listens: the host's own address (a name dialled may lead
# to a Toxiproxy listener instead); on loopback, $1 itself.
real_address() { if on_hosts; then host_address "$1"; else echo "$1"; fi; }

# The hosts file host $2 (- for the root namespace) sees: each host name at the address its
# traffic takes (address_for, lib/links.sh: directly, or through a Toxiproxy listener).
write_hosts_file() {
  local out=$1 viewer=$2 h
  {
    echo "# SkillChain's hosts (network.sh up --hosts); removed at down"
    echo "127.0.0.1 localhost"
    for h in $(hosts_list); do echo "$(address_for "$h" "$viewer") $h"; done
  } >"$out"
  chmod 644 "$out"
}

hosts_up() {
  command -v ip >/dev/null || fail "up --hosts needs iproute2 (ip)"
  [ "$(id -u)" = 0 ] || fail "up --hosts makes network namespaces and a bridge: run it as root"
  local h addr veth
  ip link show "$HOSTS_BRIDGE" >/dev/null 2>&1 && fail "bridge $HOSTS_BRIDGE exists already (another network on hosts? network.sh down first)"
  for h in $(hosts_list); do
    [ ! -e "/run/netns/$h" ] || fail "network namespace $h exists already: network.sh down first"
  done
  ip link add "$HOSTS_BRIDGE" type bridge
  ip addr add "$HOSTS_SUBNET.1/24" dev "$HOSTS_BRIDGE"
  ip link set "$HOSTS_BRIDGE" up
  for h in $(hosts_list); do
    addr=$(host_address "$h"); veth=$(host_veth "$h")
    ip netns add "$h"
    ip link add "$veth" type veth peer name "$veth-in"
    ip link set "$veth-in" netns "$h"
    ip -n "$h" link set "$veth-in" name eth0
    ip -n "$h" addr add "$addr/24" dev eth0
    ip -n "$h" link set eth0 up
    ip -n "$h" link set lo up
    ip link set "$veth" master "$HOSTS_BRIDGE" up
  done
}

# /etc/netns/<host>/hosts (which `ip netns exec` mounts over /etc/hosts) and $NET/hosts.
write_hosts_files() {
  local h
  for h in $(hosts_list); do
    mkdir -p "/etc/netns/$h"
    write_hosts_file "/etc/netns/$h/hosts" "$h"
  done
  write_hosts_file "$HOSTS_FILE" -
}

# $NET/org-hosts for the programs of each org (tests/live: LiveNetwork::host_of): the host of
# the org's CA, where it bootstraps; an org that joined (org add) from then on. On hosts only.
write_org_hosts() {
  on_hosts || return 0
  local ca
  {
    echo "# org host: where each org's programs run (its CA's host)"
    for ca in $(nodes_of ca); do echo "${NODE_ORG[$ca]} ${HOST[$ca]}"; done
  } >"$NET/org-hosts"
}

# Removes every namespace (with its veth), hosts file and the bridge of the topology's hosts,
# whether or not a state folder remembers them.
hosts_down() {
  local h
  for h in $(all_topology_hosts); do
    [ ! -e "/run/netns/$h" ] || ip netns del "$h"
    rm -f "/etc/netns/$h/hosts"
    [ ! -d "/etc/netns/$h" ] || rmdir "/etc/netns/$h"
  done
  [ ! -d /etc/netns ] || rmdir --ignore-fail-on-non-empty /etc/netns
  if ip link show "$HOSTS_BRIDGE" >/dev/null 2>&1; then ip link del "$HOSTS_BRIDGE"; fi
}

# What of the hosts is left on the machine (nothing after down): one line each.
hosts_left() {
  local h
  for h in $(all_topology_hosts); do
    [ ! -e "/run/netns/$h" ] || echo "namespace $h"
    [ ! -e "/etc/netns/$h" ] || echo "/etc/netns/$h"
    ip link show "$(host_veth "$h")" >/dev/null 2>&1 && echo "veth $(host_veth "$h")"
  done
  ip link show "$HOSTS_BRIDGE" >/dev/null 2>&1 && echo "bridge $HOSTS_BRIDGE"
  return 0
}

# The host names for this process and its children: $NET/hosts mounted over /etc/hosts in the
# private mount namespace in_hosts_view made for this process. No-op when it already is.
mount_hosts_view() {
  cmp -s "$HOSTS_FILE" /etc/hosts && return 0
  [ "${SKILLCHAIN_HOSTS_VIEW:-}" = "$$" ] || fail "internal: mount_hosts_view outside this process's mount namespace"
  mount --bind "$HOSTS_FILE" /etc/hosts || fail "could not mount $HOSTS_FILE over /etc/hosts in this mount namespace"
}

# Unmounts the view this mount namespace has (its own or its parent's copy), so that $NET/hosts
# can be removed (a file mounted in the caller's own namespace cannot be).
leave_hosts_view() {
  [ "${SKILLCHAIN_HOSTS_VIEW:-}" = "$$" ] || fail "internal: leave_hosts_view outside this process's mount namespace"
  while [ -f "$HOSTS_FILE" ] && cmp -s "$HOSTS_FILE" /etc/hosts; do umount /etc/hosts; done
}

# Runs this script again ("$@": bash SCRIPT ARGS) in a private mount namespace of its own (the
# machine's mounts unchanged), where mount_hosts_view may put the host names over /etc/hosts;
# nothing when it runs there already. unshare execs, so the pid stays: it marks the namespace.
in_hosts_view() {
  [ "${SKILLCHAIN_HOSTS_VIEW:-}" = "$$" ] && return 0
  exec unshare --mount --propagation private env SKILLCHAIN_HOSTS_VIEW=$$ "$@"
}

# The command prefix that runs a node's binary on its host: nothing on loopback.
on_host_prefix() {
  on_hosts || return 0
  printf 'ip netns exec %s ' "${HOST[$1]}"
}
