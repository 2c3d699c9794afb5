#!/usr/bin/env bash
# Eclipse Mosquitto for the VDA 5050 fleet, on loopback, by PID:
#   broker.sh start DIR PORT CATALOG   config, password file, ACL (broker-config.js) and credentials
#                                      in DIR; mosquitto runs as a child of no service manager, its
#                                      PID in DIR/mosquitto.pid, its log in DIR/mosquitto.log
#   broker.sh stop DIR                 stops the mosquitto of DIR/mosquitto.pid (and nothing else)
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
command=${1:?usage: broker.sh start DIR PORT CATALOG | stop DIR}
dir=${2:?DIR}
case "$command" in
start)
  port=${3:?PORT}
  catalog=${4:?CATALOG}
  command -v mosquitto >/dev/null || { echo "mosquitto is not installed (apt-get install -y mosquitto)" >&2; exit 1; }
  mkdir -p "$dir"
  dir="$(cd "$dir" && pwd)"
  if [[ -f "$dir/mosquitto.pid" ]] && kill -0 "$(cat "$dir/mosquitto.pid")" 2>/dev/null; then
    echo "a broker already runs from $dir (PID $(cat "$dir/mosquitto.pid"))" >&2; exit 1
  fi
  # Once per folder: a restart keeps the credentials (and -U would hash the hashes again).
  if [[ ! -f "$dir/credentials.json" ]]; then
    node "$here/broker-config.js" "$catalog" "$dir"
    mosquitto_passwd -U "$dir/passwd"
  fi
  cat > "$dir/mosquitto.conf" <<CONF
listener $port 127.0.0.1
# run as whoever starts it (as root, mosquitto would switch to a user that cannot read DIR)
user $(id -un)
allow_anonymous false
password_file $dir/passwd
acl_file $dir/acl
persistence false
max_packet_size 1048576
log_dest file $dir/mosquitto.log
log_type error
log_type warning
log_type notice
connection_messages true
CONF
  chmod 0600 "$dir/mosquitto.conf"
  mosquitto -c "$dir/mosquitto.conf" </dev/null >>"$dir/mosquitto.out" 2>&1 &
  echo $! > "$dir/mosquitto.pid"
  for _ in $(seq 50); do
    if (exec 3<>"/dev/tcp/127.0.0.1/$port") 2>/dev/null; then echo "mosquitto $(cat "$dir/mosquitto.pid") on 127.0.0.1:$port"; exit 0; fi
    kill -0 "$(cat "$dir/mosquitto.pid")" 2>/dev/null || { cat "$dir/mosquitto.out" "$dir/mosquitto.log" >&2 2>/dev/null; exit 1; }
    sleep 0.1
  done
  echo "mosquitto did not listen on $port" >&2; exit 1 ;;
stop)
  [[ -f "$dir/mosquitto.pid" ]] || exit 0
  pid=$(cat "$dir/mosquitto.pid")
  kill "$pid" 2>/dev/null || true
  for _ in $(seq 50); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
  rm -f "$dir/mosquitto.pid" ;;
*) echo "usage: broker.sh start DIR PORT CATALOG | stop DIR" >&2; exit 2 ;;
esac
