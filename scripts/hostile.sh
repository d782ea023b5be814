#!/usr/bin/env bash
# Replays issue 27's hostile cases against a popengine binary (default build/popengine) in a scratch folder:
# a symlink planted at a temporary's name mid-run, a user's file and dangling link at the probe's name, device
# nodes (mknod; needs root) and FIFOs as outputs, a user folder named OUT.partial-PID, a hand-copied results
# marker, a 2 GB sparse checkpoint, a FIFO and /dev/zero given to --resume, control bytes in a joint's name and
# concurrent learns on one folder. Each case prints PASS or FAIL; the exit status is the number of failures.
# The user's file, node and folder must come out byte-identical (compared by sha256sum of the tree).
# Only nodes made in the scratch folder are given as outputs, never the system's /dev/null: a binary without
# these fixes, run as root, replaces the node it is given with a regular file.
set -uo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
popengine=$(realpath "${1:-$root/build/popengine}")
scratch=$(mktemp -d /tmp/popengine_hostile.XXXXXX)
trap 'rm -rf "$scratch"' EXIT
failures=0
ga="$popengine ga --backend cpu --population 16 --ac 0"
learn="$popengine learn --backend cpu --mi 3 --population 16 --runs 4 --ql-iterations 2 --ql-steps 3"

verdict() {   # NAME CONDITION-STATUS
    if [ "$2" -eq 0 ]; then echo "PASS $1"; else echo "FAIL $1"; failures=$((failures + 1)); fi
}
tree_sum() { (cd "$1" && find . -print0 | sort -z | xargs -0 -I{} sh -c 'stat -c "%n %F %t:%T" "{}"; [ -f "{}" ] && [ ! -L "{}" ] && sha256sum "{}"' ) | sha256sum; }
fresh() { rm -rf "$scratch/case" && mkdir "$scratch/case" && cd "$scratch/case"; }

# 1. A symlink planted at FILE.tmpPID after the start-up check (the old, guessable temporary name).
fresh
echo "the user's file" > precious.txt
sh -c 'p=$$; (sleep 0.3; for n in race.json ck.bin; do ln -s "$PWD/precious.txt" $n.tmp$p; done) & exec '"$ga"' --mi 400 --checkpoint ck.bin --checkpoint-every 1 --out race.json' >/dev/null 2>&1
[ "$(cat precious.txt)" = "the user's file" ] && [ -f race.json ] && [ ! -L race.json ] && [ ! -L ck.bin ]
verdict "symlink planted at the temporaries of --out and --checkpoint" $?

# 2. The start-up probe: a user's file at OUT.tmpPID and a dangling link at CHECKPOINT.tmpPID.
fresh
sh -c 'echo mine > g.json.tmp$$; ln -s "$PWD/made" ck.bin.tmp$$; exec '"$ga"' --mi 2 --checkpoint ck.bin --out g.json' >/dev/null 2>&1
[ ! -e made ] && grep -qx mine g.json.tmp* && [ -n "$(find . -maxdepth 1 -name 'ck.bin.tmp*' -type l)" ]
verdict "the probe keeps a user's OUT.tmpPID and creates nothing at a dangling link's target" $?

# 3. Device nodes and FIFOs as outputs: written through, never replaced.
fresh
if mknod null c 1 3 2>/dev/null && mknod ck_null c 1 3; then
    before=$(tree_sum .)
    $ga --mi 2 --checkpoint ck_null --out null >/dev/null 2>&1 && $learn --out null >/dev/null 2>&1 &&
        $popengine ql --backend cpu --iterations 2 --checkpoint ck_null --out null >/dev/null 2>&1
    status=$?
    [ $status -eq 0 ] && [ "$(tree_sum .)" = "$before" ]
    verdict "character device nodes as ga/learn/ql --out and --checkpoint" $?
else
    echo "SKIP character device nodes (mknod needs root)"
fi
fresh
mkfifo pipe
before=$(tree_sum .)
timeout 60 cat pipe > ../from_fifo.json &
$ga --mi 2 --out pipe >/dev/null 2>&1
status=$?
wait
[ $status -eq 0 ] && [ "$(tree_sum .)" = "$before" ] && python3 -c 'import json,sys; json.load(open(sys.argv[1]))' ../from_fifo.json
verdict "a FIFO as --out is written through to its reader and kept" $?

# 4. A user folder named OUT.partial-<the run's PID>, and a hand-copied marker.
fresh
sh -c 'mkdir -p results.partial-$$/sub && echo thesis > results.partial-$$/sub/thesis.txt; exec '"$learn"' --out results' >/dev/null 2>&1
[ "$(cat results.partial-*/sub/thesis.txt)" = thesis ] && [ -f results/summary.json ]
verdict "a user folder named OUT.partial-PID is kept" $?
mkdir mine && cp results/.popengine-results mine/ && echo "months of work" > mine/thesis.txt
before=$(tree_sum mine)
$learn --out mine >/dev/null 2>&1
[ $? -eq 2 ] && [ "$(tree_sum mine)" = "$before" ]
verdict "a folder with a hand-copied marker is refused and kept" $?

# 5. Checkpoints: a 2 GB sparse file, a FIFO, /dev/zero.
fresh
truncate -s 2G sparse.ckpt
for command in ga ql; do
    /usr/bin/time -f "%e %M" -o time.txt $popengine $command --backend cpu --resume sparse.ckpt >out.txt 2>&1
    status=$?
    read -r seconds kilobytes < <(tail -1 time.txt)   # after "Command exited with non-zero status 2"
    echo "     $command --resume of a 2 GB sparse file: exit $status, $seconds s, peak $((kilobytes / 1024)) MB"
    [ $status -eq 2 ] && grep -q "is not a popengine" out.txt && awk "BEGIN{exit !($seconds < 1 && $kilobytes < 102400)}"
    verdict "$command --resume of a sparse 2 GB file: exit 2 in under 1 s and 100 MB" $?
done
mkfifo pipe
timeout 10 $popengine ga --backend cpu --resume pipe >out.txt 2>&1
grep -q "it is a FIFO, not a checkpoint file" out.txt
verdict "a FIFO given to --resume is named as such" $?
timeout 10 $popengine ql --backend cpu --resume /dev/zero >out.txt 2>&1
grep -q "it is a character device, not a checkpoint file" out.txt
verdict "/dev/zero given to --resume is named as such" $?

# 6. Terminal output: a joint named with escape sequences.
fresh
sed 's/JOINT LeftFingerBase/JOINT Left\x1b[2J\x1b]0;pwned\x07Finger/' "$root/data/cmu_07_01_walk.bvh" > named.bvh
$popengine inspect named.bvh > shown.txt 2>&1
! grep -q $'\x1b' shown.txt && grep -qF 'Left\x1b[2J' shown.txt
verdict "inspect escapes a joint name's control characters" $?

# 7. Four learns finishing together on one --out.
fresh
for seed in 1 2 3 4; do $learn --seed $seed --out results >log$seed.txt 2>&1 & done
ok=0
for job in $(jobs -p); do wait "$job" && ok=$((ok + 1)); done
[ $ok -eq 4 ] && [ "$(ls -A | grep -v '^log')" = results ]
verdict "four concurrent learns on one --out all succeed, leaving only the folder" $?

exit $failures
