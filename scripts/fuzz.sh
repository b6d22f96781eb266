#!/usr/bin/env bash
# The bounded fuzz run (docs/reliability.md): builds every libFuzzer target with clang,
# AddressSanitizer and UndefinedBehaviorSanitizer in ./build-fuzz, then fuzzes each for
# SECONDS seconds (default 60) starting from its corpus in fuzz/corpus/<name>/. New inputs
# go to build-fuzz/corpus/<name>/ (merge the interesting ones into fuzz/corpus by hand);
# a finding stops the run with the reproducer in build-fuzz/findings/.
#   scripts/fuzz.sh [SECONDS] [TARGET...]
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
seconds="${1:-60}"
shift || true
targets=("$@")
[ ${#targets[@]} -gt 0 ] || targets=(npz png manifest config mesh parameters checkpoint tiff cameras views_csv photometric export)

"$root/scripts/install-deps.sh"
need=()
command -v clang++-14 >/dev/null || need+=(clang-14)
[ -n "$(ls /usr/lib/llvm-14/lib/clang/*/lib/linux/libclang_rt.fuzzer-x86_64.a 2>/dev/null)" ] ||
  need+=(libclang-rt-14-dev)
if [ ${#need[@]} -gt 0 ]; then
  sudo=""
  [ "$(id -u)" -eq 0 ] || sudo="sudo"
  $sudo apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${need[@]}"
fi

build="$root/build-fuzz"
CXX=clang++-14 cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DSEMFIELD_FUZZ=ON \
  -DSEMFIELD_BUILD_TESTS=OFF -DSEMFIELD_BUILD_BENCH=OFF \
  -DSEMFIELD_SANITIZE=address,undefined,fuzzer-no-link >/dev/null
cmake --build "$build" -j"$(nproc)" --target "${targets[@]/%/_fuzzer}"

mkdir -p "$build/findings"
for name in "${targets[@]}"; do
  mkdir -p "$build/corpus/$name"
  echo "fuzz: $name for ${seconds} s"
  # One job: the targets that write scratch files use a folder of their own process.
  "$build/fuzz/${name}_fuzzer" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 \
    -artifact_prefix="$build/findings/${name}-" -print_final_stats=1 \
    "$build/corpus/$name" "$root/fuzz/corpus/$name" 2>&1 | grep -E "^#[0-9]+.*DONE|^stat::number_of_executed_units|ERROR|SUMMARY" || true
  if ls "$build/findings/${name}-"* >/dev/null 2>&1; then
    echo "fuzz: $name has findings in $build/findings" >&2
    exit 1
  fi
done
echo "fuzz: no findings"
