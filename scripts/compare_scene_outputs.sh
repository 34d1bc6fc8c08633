#!/usr/bin/env bash
# Byte-identity check of the shipped scenes' outputs between two builds of `sphsolid` (issue 10:
# "outputs of every shipped scene are byte-identical before and after", at 1 and 2 threads).
#
# Usage:
#   scripts/compare_scene_outputs.sh BIN_A BIN_B [SCENE.toml ...]
#       run both binaries (into a temporary folder, or $KEEP_DIR if set) and compare
#   scripts/compare_scene_outputs.sh run BIN OUT_DIR [SCENE.toml ...]
#       run one binary and keep its outputs in OUT_DIR (a baseline)
#   scripts/compare_scene_outputs.sh against BIN BASELINE_DIR [NEW_OUT_DIR]
#       run BIN on the scenes kept in BASELINE_DIR (the same scene texts, caps and thread
#       counts, copied there by `run`) and compare with the baseline; the new outputs go to
#       NEW_OUT_DIR (default: a temporary folder, removed afterwards unless they differ)
#   scripts/compare_scene_outputs.sh compare DIR_A DIR_B
#       compare two kept output folders
#   scripts/compare_scene_outputs.sh threads DIR
#       within one kept folder: compare each scene's runs at different thread counts
#
# Scenes default to every scenes/*.toml. Each scene runs as
#   BIN run SCENE --quiet --threads N --out DIR
# for N in $THREADS (default "1 2"). Every output file is compared byte for byte (cmp), except
# summary.json, which is compared as JSON without its timing fields (wall_time_s,
# particle_steps_per_second, stage_time_s), `threads` and `version`. The exit code and the
# standard error are compared too (stderr with the scene's and the output folder's paths
# replaced by placeholders), so a refused or unstable scene is compared by its message.
# One line per scene and thread count: `identical`, or what differs. Exit status: 0 if all
# identical, 1 if anything differs, 2 on a usage error.
#
# Caps (for the whole check to take minutes, not a quarter of an hour): $SCENE_CAPS is a
# space-separated list of NAME=END_TIME; a capped scene runs from a copy of its file with
# `run.end_time` set to END_TIME. Default:
#   oscillating_plate_updated_lagrangian=0.3   (the scene's 0.6 s of plate motion take ~110 s at
#                                               2 threads; 0.3 s, past the first period 0.254 s,
#                                               take 24 s at 2 threads, ~40 s at 1)
# Every other scene runs whole: the two bench scenes are short (bench_3d 2.7 s / 1.5 s at 1 / 2
# threads, bench_paper_size 0.4 s / 0.3 s), and the longest are punch_offset and punch_centred
# (9 s / 6 s) and the plates and cubes (4–11 s). Measured on the 2-core machine, 15 Dec: about
# 3 min per binary for 1 and 2 threads, 6 min for a two-binary check. SCENE_CAPS="" runs
# everything whole (about 7 min per binary).
# The copies actually run (capped or not) are kept beside the outputs (DIR/<scene>/scene.toml),
# and `against` runs exactly those, so a baseline stays comparable when scenes/ changes.
#
# Layout of a kept folder: DIR/caps.txt, DIR/threads.txt, DIR/<scene>/scene.toml,
# DIR/<scene>/t<N>/{out/,exit_code,stderr,wall_s} (wall_s is informative, never compared).
set -uo pipefail

script_dir="$(cd "$(dirname "$0")" && pwd)"
repo_dir="$(cd "$script_dir/.." && pwd)"
THREADS="${THREADS:-1 2}"
SCENE_CAPS="${SCENE_CAPS-oscillating_plate_updated_lagrangian=0.3}"
NICE="${NICE:-nice -n 5}"

usage() {
    sed -n '2,/^set -uo/p' "$0" | sed '$d' | sed 's/^# \{0,1\}//' >&2
    exit 2
}

cap_of() { # NAME -> END_TIME or empty
    local name="$1" c
    for c in $SCENE_CAPS; do
        if [[ "${c%%=*}" == "$name" ]]; then
            echo "${c#*=}"
            return
        fi
    done
}

# Writes the scene to run into DIR/<name>/scene.toml: a verbatim copy, or with run.end_time
# capped. Only the `end_time` line of the [run] table changes; tomllib checks the result.
prepare_scene() { # SRC DEST NAME
    local src="$1" dest="$2" name="$3" cap
    cap="$(cap_of "$name")"
    if [[ -z "$cap" ]]; then
        cp "$src" "$dest"
        return
    fi
    awk -v cap="$cap" '
        /^[ \t]*\[/ { in_run = ($0 ~ /^[ \t]*\[run\][ \t]*(#.*)?$/) }
        in_run && /^[ \t]*end_time[ \t]*=/ { sub(/^[ \t]*end_time[ \t]*=[ \t]*/, ""); print "end_time = " cap "   # capped by scripts/compare_scene_outputs.sh; the scene has: " $0; next }
        { print }
    ' "$src" >"$dest"
    python3 - "$dest" "$cap" <<'EOF' || { echo "error: could not cap run.end_time in $src" >&2; exit 2; }
import sys, tomllib
with open(sys.argv[1], "rb") as f:
    scene = tomllib.load(f)
assert scene["run"]["end_time"] == float(sys.argv[2]), scene["run"]
EOF
}

# Runs BIN on DIR/<name>/scene.toml at each thread count.
run_scene() { # BIN DIR NAME
    local bin="$1" dir="$2" name="$3" n rd scene err rc t0 t1
    scene="$dir/$name/scene.toml"
    for n in $THREADS; do
        rd="$dir/$name/t$n"
        rm -rf "$rd"
        mkdir -p "$rd"
        t0=$(date +%s.%N)
        $NICE "$bin" run "$scene" --quiet --threads "$n" --out "$rd/out" >"$rd/stdout" 2>"$rd/stderr.raw"
        rc=$?
        t1=$(date +%s.%N)
        echo "$rc" >"$rd/exit_code"
        err="$(cat "$rd/stderr.raw")"
        err="${err//"$rd/out"/<OUT>}"
        err="${err//"$scene"/<SCENE>}"
        printf '%s\n' "$err" >"$rd/stderr"
        rm -f "$rd/stderr.raw"
        # stdout is empty under --quiet; keep it in the comparison by moving it to stderr's side.
        if [[ -s "$rd/stdout" ]]; then cat "$rd/stdout" >>"$rd/stderr"; fi
        rm -f "$rd/stdout"
        python3 -c "import sys; print(f'{float(sys.argv[2]) - float(sys.argv[1]):.2f}')" "$t0" "$t1" >"$rd/wall_s"
        printf '  ran %-45s threads %s: exit %s, %s s\n' "$name" "$n" "$rc" "$(cat "$rd/wall_s")" >&2
    done
}

run_all() { # BIN DIR SCENE...
    local bin="$1" dir="$2" src name
    shift 2
    if [[ ! -x "$bin" ]]; then
        echo "error: $bin is not an executable" >&2
        exit 2
    fi
    mkdir -p "$dir"
    echo "$SCENE_CAPS" >"$dir/caps.txt"
    echo "$THREADS" >"$dir/threads.txt"
    echo "binary: $bin" >"$dir/binary.txt"
    for src in "$@"; do
        name="$(basename "$src" .toml)"
        mkdir -p "$dir/$name"
        prepare_scene "$src" "$dir/$name/scene.toml" "$name"
        run_scene "$bin" "$dir" "$name"
    done
}

# Compares two run folders (…/t<N>); prints what differs, one item per line; nothing if identical.
compare_runs() { # RUN_A RUN_B
    local a="$1" b="$2" f
    for f in exit_code stderr; do
        if ! cmp -s "$a/$f" "$b/$f"; then echo "$f"; fi
    done
    if [[ ! -d "$a/out" && ! -d "$b/out" ]]; then return; fi
    {
        (cd "$a/out" 2>/dev/null && find . -type f | sed 's|^\./||')
        (cd "$b/out" 2>/dev/null && find . -type f | sed 's|^\./||')
    } | sort -u | while read -r f; do
        if [[ ! -f "$a/out/$f" ]]; then echo "$f (only in the second)"; continue; fi
        if [[ ! -f "$b/out/$f" ]]; then echo "$f (only in the first)"; continue; fi
        if [[ "$f" == "summary.json" ]]; then
            python3 - "$a/out/$f" "$b/out/$f" <<'EOF'
import json, sys
IGNORED = ("wall_time_s", "particle_steps_per_second", "stage_time_s", "threads", "version")
a, b = (json.load(open(p)) for p in sys.argv[1:3])
for d in (a, b):
    for k in IGNORED:
        d.pop(k, None)
keys = sorted(k for k in set(a) | set(b) if a.get(k, "<missing>") != b.get(k, "<missing>"))
if keys:
    print("summary.json (" + ", ".join(f"{k}: {a.get(k, '<missing>')!r} vs {b.get(k, '<missing>')!r}" for k in keys) + ")")
EOF
        elif ! cmp -s "$a/out/$f" "$b/out/$f"; then
            echo "$f"
        fi
    done
}

# Prints one line for a comparison; returns 1 if it differs.
report() { # LABEL DIFFS
    local label="$1" diffs="$2"
    if [[ -z "$diffs" ]]; then
        printf '%-72s identical\n' "$label"
        return 0
    fi
    local n
    n=$(printf '%s\n' "$diffs" | wc -l)
    printf '%-72s DIFFERS (%s): %s\n' "$label" "$n" "$(printf '%s\n' "$diffs" | head -n 8 | paste -sd '|' | sed 's/|/; /g')$([[ $n -gt 8 ]] && echo '; ...')"
    return 1
}

compare_dirs() { # DIR_A DIR_B
    local a="$1" b="$2" status=0 s name rd n diffs
    for s in "$a"/*/; do
        name="$(basename "$s")"
        [[ -f "$a/$name/scene.toml" ]] || continue
        for rd in "$a/$name"/t*/; do
            n="$(basename "$rd")"
            n="${n#t}"
            if [[ ! -d "$b/$name/t$n" ]]; then
                report "$name, $n thread(s)" "not run in $b" || status=1
                continue
            fi
            if ! cmp -s "$a/$name/scene.toml" "$b/$name/scene.toml"; then
                echo "note: $name: the scene files run differ (see $a/$name/scene.toml, $b/$name/scene.toml)"
            fi
            diffs="$(compare_runs "$a/$name/t$n" "$b/$name/t$n")"
            report "$name, $n thread(s) ($(cat "$a/$name/t$n/wall_s") s / $(cat "$b/$name/t$n/wall_s") s)" "$diffs" || status=1
        done
    done
    for s in "$b"/*/; do
        name="$(basename "$s")"
        if [[ -f "$b/$name/scene.toml" && ! -d "$a/$name" ]]; then
            report "$name" "not run in $a" || status=1
        fi
    done
    return $status
}

compare_threads() { # DIR
    local d="$1" status=0 s name runs first rd diffs
    for s in "$d"/*/; do
        name="$(basename "$s")"
        [[ -f "$d/$name/scene.toml" ]] || continue
        runs=("$d/$name"/t*)
        first="${runs[0]}"
        for rd in "${runs[@]:1}"; do
            diffs="$(compare_runs "$first" "$rd")"
            report "$name, $(basename "$first" | tr -d t) vs $(basename "$rd" | tr -d t) threads ($(cat "$first/wall_s") s / $(cat "$rd/wall_s") s)" "$diffs" || status=1
        done
    done
    return $status
}

default_scenes() {
    ls "$repo_dir"/scenes/*.toml
}

mode="${1:-}"
case "$mode" in
    "" | -h | --help) usage ;;
    run)
        [[ $# -ge 3 ]] || usage
        bin="$(realpath "$2")"
        out="$3"
        shift 3
        if [[ $# -eq 0 ]]; then mapfile -t scenes < <(default_scenes); else scenes=("$@"); fi
        run_all "$bin" "$out" "${scenes[@]}"
        echo "outputs kept in $out"
        ;;
    against)
        [[ $# -ge 3 ]] || usage
        bin="$(realpath "$2")"
        base="$3"
        new="${4:-}"
        [[ -f "$base/caps.txt" ]] || { echo "error: $base is not a folder written by \`$0 run\`" >&2; exit 2; }
        SCENE_CAPS=""  # the baseline's scene copies are already capped
        THREADS="$(cat "$base/threads.txt")"
        keep=1
        if [[ -z "$new" ]]; then
            new="$(mktemp -d /tmp/compare_scene_outputs.XXXXXX)"
            keep=0
        fi
        mkdir -p "$new"
        echo "$THREADS" >"$new/threads.txt"
        cp "$base/caps.txt" "$new/caps.txt"
        echo "binary: $bin" >"$new/binary.txt"
        for s in "$base"/*/; do
            name="$(basename "$s")"
            [[ -f "$base/$name/scene.toml" ]] || continue
            mkdir -p "$new/$name"
            cp "$base/$name/scene.toml" "$new/$name/scene.toml"
            run_scene "$bin" "$new" "$name"
        done
        compare_dirs "$base" "$new"
        status=$?
        if [[ $keep -eq 0 && $status -eq 0 ]]; then rm -rf "$new"; else echo "new outputs kept in $new"; fi
        exit $status
        ;;
    compare)
        [[ $# -eq 3 ]] || usage
        compare_dirs "$2" "$3"
        exit $?
        ;;
    threads)
        [[ $# -eq 2 ]] || usage
        compare_threads "$2"
        exit $?
        ;;
    *)
        [[ $# -ge 2 ]] || usage
        bin_a="$(realpath "$1")"
        bin_b="$(realpath "$2")"
        shift 2
        if [[ $# -eq 0 ]]; then mapfile -t scenes < <(default_scenes); else scenes=("$@"); fi
        work="${KEEP_DIR:-$(mktemp -d /tmp/compare_scene_outputs.XXXXXX)}"
        run_all "$bin_a" "$work/a" "${scenes[@]}"
        run_all "$bin_b" "$work/b" "${scenes[@]}"
        compare_dirs "$work/a" "$work/b"
        status=$?
        if [[ -z "${KEEP_DIR:-}" && $status -eq 0 ]]; then rm -rf "$work"; else echo "outputs kept in $work"; fi
        exit $status
        ;;
esac
