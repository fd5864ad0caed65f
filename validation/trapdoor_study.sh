#!/usr/bin/env bash
# The seed's trapdoor study with the sand of docs/calibration.md (issue 13 §3): every run of the
# tables of docs/trapdoor.md. Since session 22 the presets (quick, quick-*, pn11550, pn27202, hb2) run the
# calibrated SAND_H3D; the soils and slab sweeps carry the hand-calibrated V1 of the tables made before.
# One run after the other, each on all cores. About 10–11 h on 2 cores (the slab series alone about 3.5 h, hb2 2.5 h).
#   bash validation/trapdoor_study.sh [RUNS_DIR]        # default runs/study; skips finished runs
# Each step is resumable: a killed run continues from its checkpoint when the script is started again.
set -u
out=${1:-runs/study}
mkdir -p "$out"
log="$out/study.log"
step() {  # step NAME COMMAND...: run unless NAME/summary.json (or NAME.done) exists, log the wall time
  local name=$1; shift
  if [ -f "$out/$name/summary.json" ] || [ -f "$out/$name.done" ]; then return; fi
  echo "$(date -u +%FT%TZ) start $name: $*" >> "$log"
  local t0=$SECONDS
  if "$@" >> "$out/$name.log" 2>&1; then
    echo "$(date -u +%FT%TZ) done  $name in $((SECONDS - t0)) s" >> "$log"
    touch "$out/$name.done"
  else
    echo "$(date -u +%FT%TZ) FAILED $name after $((SECONDS - t0)) s (see $out/$name.log)" >> "$log"
  fi
}
run() {  # run NAME PRESET: a preset into its own folder, resumed if a checkpoint exists
  local name=$1 preset=$2
  if [ -d "$out/$name/checkpoint" ]; then
    step "$name" mesosph run --resume "$out/$name" --no-progress
  else
    step "$name" mesosph run --preset "$preset" --out "$out/$name" --no-progress
  fi
}
run quick quick
# the same bed with the FE steel door, and with the rigid door and a 0.1 % longer ramp (how far two
# nearly identical runs drift apart): docs/trapdoor.md "The rigid and the FE door"
pyrun() {  # pyrun NAME OVERRIDES_JSON: the quick preset with overrides (resumed if a checkpoint exists)
  local name=$1 ov=$2
  step "$name" python -c "import json, pathlib, sys, mesosph
out = pathlib.Path(sys.argv[1])
if (out / 'checkpoint').exists():
    mesosph.resume(out)
else:
    mesosph.run_case(mesosph.preset('quick', json.loads(sys.argv[2])), out)" "$out/$name" "$ov"
}
# three realisations of each door (ramps of 10.00, 10.01 and 10.02 ms): validation/door_rigid_vs_fe.py
pyrun quick-fe '{"run": {"name": "trapdoor-quick-fe"}, "scenario": {"door": "fe"}}'
pyrun quick-ramp '{"run": {"name": "trapdoor-quick-ramp"}, "scenario": {"ramp_time": 0.01001}}'
pyrun quick-fe-ramp '{"run": {"name": "trapdoor-quick-fe-ramp"}, "scenario": {"door": "fe", "ramp_time": 0.01001}}'
pyrun quick-ramp2 '{"run": {"name": "trapdoor-quick-ramp2"}, "scenario": {"ramp_time": 0.01002}}'
pyrun quick-fe-ramp2 '{"run": {"name": "trapdoor-quick-fe-ramp2"}, "scenario": {"door": "fe", "ramp_time": 0.01002}}'
# three more realisations of each door, on lattices jittered by 10⁻⁴ Δx (seeds 1–3): the perfect
# lattice's start is degenerate, the ramps barely perturb it (docs/trapdoor.md "The rigid and the FE door")
for sd in 1 2 3; do
  pyrun quick-j$sd "{\"run\": {\"name\": \"trapdoor-quick-j$sd\"}, \"realisation\": {\"jitter_over_dx\": 1e-4, \"seed\": $sd}}"
  pyrun quick-fe-j$sd "{\"run\": {\"name\": \"trapdoor-quick-fe-j$sd\"}, \"realisation\": {\"jitter_over_dx\": 1e-4, \"seed\": $sd}, \"scenario\": {\"door\": \"fe\"}}"
done
run quick-dp quick-dp
step soils mesosph sweep examples/sweep_trapdoor_soils.toml --out "$out/soils" --workers 2 --threads-per-run 1 --no-progress
step phig mesosph sweep examples/sweep_trapdoor_phig.toml --out "$out/phig" --workers 2 --threads-per-run 1 --no-progress
step slab_hb mesosph sweep examples/sweep_trapdoor_slab_hb.toml --out "$out/slab_hb" --workers 2 --threads-per-run 1 --no-progress
run pn11550 seed-pn11550
run pn27202 seed-pn27202
run hb2 hb2
echo "$(date -u +%FT%TZ) study complete" >> "$log"
# the tables of docs/trapdoor.md
python validation/door_rigid_vs_fe.py --rigid "$out/quick" "$out/quick-ramp" "$out/quick-ramp2" \
  --fe "$out/quick-fe" "$out/quick-fe-ramp" "$out/quick-fe-ramp2" > "$out/door_rigid_vs_fe.txt"
python validation/door_rigid_vs_fe.py --rigid "$out/quick-j1" "$out/quick-j2" "$out/quick-j3" \
  --fe "$out/quick-fe-j1" "$out/quick-fe-j2" "$out/quick-fe-j3" > "$out/door_rigid_vs_fe_jitter.txt"
python validation/trapdoor_series.py "$out/phig" --fig "$out/figures/phig" > "$out/phig_table.md"
python validation/trapdoor_series.py "$out/quick" "$out/quick-fe" "$out/quick-dp" "$out/slab_hb" "$out/pn11550" "$out/pn27202" "$out/hb2" \
  --csv "$out/study_table.csv" > "$out/study_table.md"
