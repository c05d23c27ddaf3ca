#!/usr/bin/env bash
# On a machine with a real GPU: build, run the CPU/GPU parity tests and the paper-table bench,
# time the scale figures and the dynamic-traffic tables, and compare the GPU's tables with the
# CPU's for UAVs above 22.5 m.
# The GPU tests (the `gpu` test binary) report the tests that need an adapter as ignored when
# wgpu finds none, so this script fails loudly when any is ignored. SKYHAUL_WGPU_BACKENDS=vulkan|gl
# picks backends.
set -euo pipefail
cd "$(dirname "$0")/.."

cargo build --release
out=$(cargo test --release --test gpu gpu:: -- --test-threads=1 2>&1 | tee /dev/stderr)
if ! grep -q "; 0 ignored;" <<<"$out"; then
    echo "gpu-check: no GPU adapter on this machine" >&2
    exit 1
fi
grep -q "^adapter: .*hardware" <<<"$out" || echo "gpu-check: warning: the best adapter is a software one" >&2
cargo bench --bench table
# The scale figures of docs/PERFORMANCE.md with the GPU beside the CPU, and the two example
# scenarios' tables on the GPU (the fine grid: 2.4 million placements, streamed, top 100).
out=${OUT:-$(mktemp -d)}
scripts/scale.py --out "$out/scale.md" --runs 3 --backends cpu,gpu
for s in four-uav fine-grid; do
    /usr/bin/time -v ./target/release/skyhaul table --scenario "examples/scenarios/$s.toml" \
        --backend gpu --top 100 --out "$out/$s" 2>&1 | grep -E "placements|Maximum resident"
done
# The dynamic traffic model (docs/TRAFFIC.md §T8): the GPU twin's parity tests, then the paper
# table with dynamic traffic (2 s, 4 000 slots per placement) on the CPU and on the GPU, the
# figures of docs/PERFORMANCE.md's dynamic-traffic subsection.
out_t=$(cargo test --release --test gpu traffic_gpu:: -- --test-threads=1 2>&1 | tee /dev/stderr)
if ! grep -q "; 0 ignored;" <<<"$out_t"; then
    echo "gpu-check: no GPU adapter for the traffic tests" >&2
    exit 1
fi
printf '[traffic]\nmodel = "dynamic"\n' > "$out/dynamic.toml"
for b in cpu gpu; do
    /usr/bin/time -v ./target/release/skyhaul table --scenario "$out/dynamic.toml" \
        --backend "$b" --out "$out/dynamic-$b" 2>&1 | grep -E "placements|Elapsed|Maximum resident"
done
# UAVs above 22.5 m (SPEC.md 4.1): five heights on both sides of 22.5 m and of 100 m, under
# both access models, every phase's GPU table against the CPU's by SPEC.md 11's rules
# (scripts/compare-tables.py; 27 000 placements a table, where the parity tests above hold
# 4 096 in memory).
heights='[candidates]
z_m = [10.0, 20.0, 50.0, 150.0, 300.0]
uav1 = { x_m = [171.0, 257.0, 428.0], y_m = [-342.0, -171.0] }
uav2 = { x_m = [-428.0, -257.0, -171.0], y_m = [-342.0, -171.0] }
uav3 = { x_m = [-257.0, 0.0, 257.0], y_m = [171.0, 342.0] }'
printf '%s\n' "$heights" > "$out/heights-36777.toml"
printf '[propagation]\nuav_access = "a2g"\n%s\n' "$heights" > "$out/heights-a2g.toml"
for s in heights-36777 heights-a2g; do
    for b in cpu gpu; do
        ./target/release/skyhaul table --scenario "$out/$s.toml" --all-phases --backend "$b" \
            --out "$out/$s-$b" | grep -E "^phase 0"
    done
    for p in 0 1 2 3 4 5; do
        scripts/compare-tables.py --scenario "$out/$s.toml" --phase "$p" "$out/$s-cpu" "$out/$s-gpu"
    done
done
