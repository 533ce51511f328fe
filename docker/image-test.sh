#!/usr/bin/env bash
# `make image-test`: runs the image the way deploy/k8s runs it (read-only
# root filesystem, /tmp and the structure cache as the only writable paths,
# no capabilities, no privilege escalation; published on loopback only) and
# checks, through the published port:
#   /readyz within the start-up budget, and every model on OpenVINO (the
#     trimmed plugin folder loads; on a CPU the plugin does not serve, the
#     CPU EP and the reason); the image's HEALTHCHECK passes;
#   a 512² render of 5IY4 (upload) is a 512x512 PNG; by ID from the cache
#     volume (offline) too;
#   an MP4 animation job (the image's ffmpeg, its temporary files in /tmp);
#   the service process is not root (uid 10001, seen from the host);
#   SIGTERM while renders run: every accepted request still gets its image,
#     and the container exits 0 within the grace period;
#   `prot2prot batch` in the image renders its shard (from the Indexed Job's
#     environment) into an output volume.
# It runs under the Deployment's CPU and memory limits.
# Usage: docker/image-test.sh [IMAGE]   (default localhost/prot2prot:dev)
set -euo pipefail
cd "$(dirname "$0")/.."
export CONTAINERS_CONF=${CONTAINERS_CONF:-$PWD/docker/containers.conf}
IMAGE=${1:-localhost/prot2prot:dev}
# A free loopback port unless one is given.
PORT=${PROT2PROT_IMAGE_TEST_PORT:-$(python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')}
READY_S=${PROT2PROT_IMAGE_TEST_READY_S:-240}
EXAMPLE=../shared/structures/examples/5iy4.pdb
URL=http://127.0.0.1:$PORT
NAME=prot2prot-image-test-$$
WORK=$(mktemp -d)
t0=$(date +%s)

log() { echo "image-test: $*" >&2; }
fail() {
    log "FAIL: $*"
    podman logs --tail 40 "$NAME" >&2 2>&1 || true
    exit 1
}
cleanup() {
    podman rm -f -t 0 "$NAME" >/dev/null 2>&1 || true
    rm -rf "$WORK"
}
trap cleanup EXIT

[ -f "$EXAMPLE" ] || fail "$EXAMPLE is missing (the shared structures beside the repository)"
podman image exists "$IMAGE" || fail "no image $IMAGE: run \`make image\`"

# The cache volume holds 5IY4 as a fetch would have left it.
mkdir -p "$WORK/structures"
gzip -c "$EXAMPLE" >"$WORK/structures/5IY4.cif.gz"
chown -R 10001:10001 "$WORK/structures"

# Under the Deployment's limits: a start or a render that needs more fails here.
read -r LIMIT_CPU LIMIT_MIB < <(python3 -c '
import re
t = open("deploy/k8s/base/deployment.yaml").read()
m = re.search(r"limits:\s*\n\s*cpu:\s*\"?([\d.]+)\"?\s*\n\s*memory:\s*(\d+)Mi", t)
print(*m.groups())')
[ -n "${LIMIT_MIB:-}" ] || fail "no CPU and memory limits found in deploy/k8s/base/deployment.yaml"
podman run -d --name "$NAME" --no-healthcheck --cpus "$LIMIT_CPU" --memory "${LIMIT_MIB}m" \
    --read-only --tmpfs /tmp:rw,size=256m \
    -v "$WORK/structures:/var/lib/prot2prot/structures:rw" \
    --cap-drop ALL --security-opt no-new-privileges \
    -e PROT2PROT_OFFLINE=true -e PROT2PROT_LOG_FORMAT=json \
    -p "127.0.0.1:$PORT:8080" "$IMAGE" >/dev/null 2>"$WORK/run.err" \
    || fail "podman run: $(cat "$WORK/run.err")"

for _ in $(seq "$READY_S"); do
    if curl -fsS -o "$WORK/ready.json" "$URL/readyz" 2>/dev/null; then break; fi
    [ "$(podman inspect -f '{{.State.Running}}' "$NAME")" = true ] || fail "the container exited before it was ready"
    sleep 1
done
[ -s "$WORK/ready.json" ] || fail "/readyz not ready within ${READY_S} s"
log "ready after $(($(date +%s) - t0)) s"
# The image's HEALTHCHECK command (bash /dev/tcp, no curl in the image),
# run by hand: podman's timers for it need systemd.
mapfile -t hc < <(podman image inspect "$IMAGE" | python3 -c '
import json, sys
t = json.load(sys.stdin)[0]["Healthcheck"]["Test"]
assert t[0] == "CMD", t
print(*t[1:], sep="\n")')
[ ${#hc[@]} -gt 0 ] || fail "the image has no HEALTHCHECK"
podman exec "$NAME" "${hc[@]}" || fail "the image's HEALTHCHECK does not pass: ${hc[*]}"
# The plugin offers Intel CPUs only: elsewhere the CPU EP serves every model,
# and /readyz says so (the plugin loaded: that check runs after loading it).
python3 - "$WORK/ready.json" <<'EOF' || fail "/readyz: not every model on OpenVINO (on an Intel CPU) or on the CPU EP with the reason"
import json, sys
r = json.load(open(sys.argv[1]))
eps = {m["id"]: m["ep"] for m in r["models"]}
intel = any(l.startswith("vendor_id") and l.rstrip().endswith("GenuineIntel") for l in open("/proc/cpuinfo"))
want = "openvino" if intel else "cpu"
assert r["ready"] and eps and all(e == want for e in eps.values()), (eps, r.get("openvino_unavailable"))
assert intel or "it serves Intel CPUs only" in (r.get("openvino_unavailable") or ""), r.get("openvino_unavailable")
EOF

# A PNG of the given size: signature, IHDR, IEND, and not a flat image.
check_png() {
    python3 - "$1" "$2" <<'EOF'
import struct, sys, zlib
b = open(sys.argv[1], "rb").read()
size = int(sys.argv[2])
assert b[:8] == b"\x89PNG\r\n\x1a\n" and b[12:16] == b"IHDR", "not a PNG"
w, h = struct.unpack(">II", b[16:24])
assert (w, h) == (size, size), f"{w}x{h}, expected {size}x{size}"
assert b.endswith(b"IEND\xaeB`\x82"), "truncated"
# Concatenated IDAT data decompresses and is not all one value.
pos, data = 8, b""
while pos < len(b):
    n, = struct.unpack(">I", b[pos:pos + 4])
    if b[pos + 4:pos + 8] == b"IDAT":
        data += b[pos + 8:pos + 8 + n]
    pos += 12 + n
raw = zlib.decompress(data)
assert len(set(raw[1:1 + 3 * w])) > 1 or len(set(raw)) > 8, "flat image"
EOF
}

code=$(curl -sS -o "$WORK/upload.png" -w '%{http_code}' -F "structure=@$EXAMPLE" \
    -F 'options={"style": "chalk", "size": 512, "viewport": {"fit": true}}' "$URL/v1/render")
[ "$code" = 200 ] || fail "upload render: HTTP $code: $(head -c 300 "$WORK/upload.png")"
check_png "$WORK/upload.png" 512 || fail "upload render is not a 512x512 PNG"
code=$(curl -sS -o "$WORK/id.png" -w '%{http_code}' \
    "$URL/v1/render?pdb_id=5IY4&style=simple_surf&size=512&viewport=%7B%22fit%22%3Atrue%7D")
[ "$code" = 200 ] || fail "render by ID from the cache volume: HTTP $code: $(head -c 300 "$WORK/id.png")"
check_png "$WORK/id.png" 512 || fail "render by ID is not a 512x512 PNG"
log "512² renders of 5IY4 (upload, ID from the cache volume): PNG ok"

curl -sS -o /dev/null -D "$WORK/job.headers" -F "structure=@$EXAMPLE" \
    -F 'options={"style": "chalk", "size": 256, "viewport": {"fit": true}, "animation": {"kind": "turntable", "frames": 8}, "format": "mp4"}' \
    "$URL/v1/animations"
loc=$(tr -d '\r' <"$WORK/job.headers" | awk 'tolower($1) == "location:" {print $2}')
[ -n "$loc" ] || fail "animation job: no Location ($(head -1 "$WORK/job.headers"))"
for _ in $(seq 60); do
    state=$(curl -fsS "$URL$loc" | python3 -c 'import json,sys; print(json.load(sys.stdin)["state"])')
    case $state in done) break ;; failed | cancelled) fail "animation job $state" ;; esac
    sleep 0.5
done
curl -fsS -o "$WORK/anim.mp4" "$URL$loc/result" || fail "animation result"
[ "$(head -c 12 "$WORK/anim.mp4" | tail -c 8 | head -c 4)" = ftyp ] || fail "animation result is not an MP4"
log "MP4 animation job: ok ($(stat -c %s "$WORK/anim.mp4") bytes)"

pid=$(podman inspect -f '{{.State.Pid}}' "$NAME")
uid=$(ps -o uid= -p "$pid" | tr -d ' ')
[ "$uid" = 10001 ] || fail "the service runs as uid $uid, not 10001"
[ "$(awk '/^CapEff/ {print $2}' "/proc/$pid/status")" = 0000000000000000 ] || fail "the service has capabilities"
log "non-root: uid $uid, no capabilities"

# Six 1024² renders (one worker: a second or more of work); SIGTERM once all
# six are accepted (finished, running or queued) and one is running: each
# must still answer 200 with its image.
for i in 1 2 3 4 5 6; do
    curl -sS -o "$WORK/term-$i.png" -w '%{http_code}' -F "structure=@$EXAMPLE" \
        -F "options={\"style\": \"chalk\", \"size\": 1024, \"viewport\": {\"fit\": true, \"euler\": {\"y\": $((i * 30))}}}" \
        "$URL/v1/render" >"$WORK/term-$i.code" 2>&1 &
done
running=no
for _ in $(seq 200); do
    metrics=$(curl -fsS "$URL/metrics" 2>/dev/null || true)
    inflight=$(awk '$1 == "prot2prot_renders_in_flight" {print $2}' <<<"$metrics")
    queued=$(awk '$1 == "prot2prot_render_queue_depth" {print $2}' <<<"$metrics")
    finished=0
    for i in 1 2 3 4 5 6; do [ -s "$WORK/term-$i.code" ] && finished=$((finished + 1)); done
    if [ "${inflight:-0}" -ge 1 ] && [ $((${inflight:-0} + ${queued:-0} + finished)) -ge 6 ]; then
        running=yes
        break
    fi
    sleep 0.05
done
[ $running = yes ] || fail "no render in flight to interrupt"
t_term=$(date +%s.%N)
podman kill --signal TERM "$NAME" >/dev/null
wait
exit_code=$(podman wait "$NAME")
t_exit=$(date +%s.%N)
[ "$exit_code" = 0 ] || fail "exit code $exit_code after SIGTERM"
for i in 1 2 3 4 5 6; do
    [ "$(cat "$WORK/term-$i.code")" = 200 ] || fail "request $i during shutdown: $(cat "$WORK/term-$i.code")"
    check_png "$WORK/term-$i.png" 1024 || fail "request $i during shutdown: not a 1024x1024 PNG"
done
podman logs "$NAME" >"$WORK/log" 2>&1
grep -q "shutdown signal" "$WORK/log" || fail "no shutdown line in the log: $(tail -3 "$WORK/log")"
log "SIGTERM during renders: 6/6 answered, exit 0 after $(python3 -c "print(f'{$t_exit - $t_term:.1f}')") s"
# `prot2prot batch` as the Indexed Job runs it: shard 1 of 2 from the
# environment, read-only root, the list and outputs on volumes, IDs from the
# cache volume.
mkdir -p "$WORK/jobs" "$WORK/out"
cp "$EXAMPLE" "$WORK/jobs/5iy4.pdb"
cat >"$WORK/jobs/jobs.jsonl" <<'EOF'
5IY4
/jobs/5iy4.pdb
{"structure": "5IY4", "viewport": {"fit": true, "euler": {"y": 90}}, "out": "side.png"}
{"structure": "/jobs/5iy4.pdb", "style": "simple_surf", "out": "thumbs/5iy4.jpg"}
EOF
chown -R 10001:10001 "$WORK/out"
podman run --rm --read-only --tmpfs /tmp --cpus "$LIMIT_CPU" --memory "${LIMIT_MIB}m" \
    --cap-drop ALL --security-opt no-new-privileges \
    -v "$WORK/jobs:/jobs:ro" -v "$WORK/out:/out:rw" \
    -v "$WORK/structures:/var/lib/prot2prot/structures:rw" \
    -e JOB_COMPLETION_INDEX=1 -e PROT2PROT_SHARD_COUNT=2 -e PROT2PROT_OFFLINE=true \
    "$IMAGE" batch /jobs/jobs.jsonl --out /out --style chalk --size 256 >"$WORK/batch.log" 2>&1 \
    || fail "batch in the image: $(tail -5 "$WORK/batch.log")"
grep -q "shard 1/2: 2 jobs: 2 rendered" "$WORK/batch.log" || fail "batch: $(tail -3 "$WORK/batch.log")"
check_png "$WORK/out/5iy4.png" 256 || fail "batch: 5iy4.png is not a 256x256 PNG"
[ "$(head -c 2 "$WORK/out/thumbs/5iy4.jpg" | od -An -tx1 | tr -d ' ')" = ffd8 ] || fail "batch: thumbs/5iy4.jpg is not a JPEG"
[ ! -e "$WORK/out/5IY4.png" ] && [ ! -e "$WORK/out/side.png" ] || fail "batch: shard 1 rendered shard 0's jobs"
log "batch, shard 1 of 2 as an Indexed Job runs it: its 2 of 4 jobs rendered"

log "PASS in $(($(date +%s) - t0)) s (limits: $LIMIT_CPU CPU, $LIMIT_MIB MiB)"
