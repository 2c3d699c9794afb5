# Sourced by every benchmark that brings up networks of its own, from the repository's root:
#   bench_network PROFILE BIN RESULTS
# sets the networks' folder (out/bench-network unless SKILLCHAIN_NETWORK_DIR names one), installs
# Fabric, builds the bench binary BIN with PROFILE (release or debug) into $bench, makes the
# results folder benchmarks/results/RESULTS into $out, and takes the network down on exit,
# whatever happens.
bench_network() {
  local profile=$1 bin=$2 release=()
  [ "$profile" = release ] && release=(--release)
  export SKILLCHAIN_NETWORK_DIR=${SKILLCHAIN_NETWORK_DIR:-$PWD/out/bench-network}
  bash fabric-network/install.sh
  cargo build "${release[@]}" --locked -q -p skillchain-benchmarks --bin "$bin"
  bench="${CARGO_TARGET_DIR:-target}/$profile/$bin"
  out=benchmarks/results/$3
  mkdir -p "$out"
  trap 'bash fabric-network/network.sh down >/dev/null 2>&1 || true' EXIT
}
